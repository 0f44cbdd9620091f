#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) and runs them. docs/reliability.md explains
# the targets, the limits and the results so far.
#
#   scripts/fuzz.sh --smoke                     CI: build, replay seeds + regression corpus through
#                                               every target, then fuzz each target 60 s
#   scripts/fuzz.sh --state DIR [--time S | --runs N] [TARGET...]
#                                               fuzz each TARGET (default: all) for S seconds or
#                                               N executions, one after another
#
# Options:
#   --state DIR   corpus, logs, crash artifacts and execution totals, kept between runs: a second
#                 run with the same DIR resumes from the saved corpus and adds to the totals.
#                 Keep it outside the repository. Default: <build dir>/fuzz-state.
#   --time S      seconds per target (smoke: 60)        --runs N   executions per target
#   --jobs J      targets fuzzed at the same time (default 1), each under nice -n 19
#   --build-dir D build folder (default build-fuzz)     --no-build  use the binaries as built
#
# Limits on every run: -timeout=1 (an input taking over 1 s is a hang), -rss_limit_mb=2048,
# -malloc_limit_mb=1024 (one allocation over 1 GiB is a failure: hostile counts must not be
# allocated), -max_len as below. A timeout is replayed alone three times before it counts: on
# a loaded machine a run can be starved of CPU for a second; a timeout that does not reproduce
# is kept under <state>/unconfirmed/ and the run goes on.
# Stop a long run with kill -INT -- -<process group of fuzz.sh>: each fuzzer prints its final
# statistics, its count is added to the totals, and the corpus is kept for the next run.
# Exit status: 0 when no crash, leak, confirmed hang or sanitizer report; 1 otherwise.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

smoke=0 build=1 time_s="" runs="" jobs=1 state="" build_dir=build-fuzz
targets=()
while [ $# -gt 0 ]; do
  case $1 in
    --smoke) smoke=1 ;;
    --state) state=$2; shift ;;
    --time) time_s=$2; shift ;;
    --runs) runs=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --build-dir) build_dir=$2; shift ;;
    --no-build) build=0 ;;
    -h | --help) sed -n '2,29p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1") ;;
  esac
  shift
done
[ $smoke -eq 1 ] && [ -z "$time_s" ] && [ -z "$runs" ] && time_s=60
[ -z "$time_s" ] && [ -z "$runs" ] && time_s=600
state=${state:-$build_dir/fuzz-state}
mkdir -p "$state"
state=$(cd "$state" && pwd)

if [ $build -eq 1 ]; then
  echo "== fuzz.sh: building the fuzz targets in $build_dir (clang, ASan + UBSan)"
  CC=clang CXX=clang++ cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DFAS_BUILD_FUZZERS=ON -DFAS_BUILD_TESTS=OFF -DFAS_BUILD_EXAMPLES=OFF -DFAS_BUILD_BENCH=OFF \
    -DFAS_WERROR=ON >/dev/null
  cmake --build "$build_dir" --target fas_fuzzers --parallel "$(nproc)"
fi
bin=$build_dir/tests/fuzz
all_targets=()
for t in ply pcd gltf obj hierarchy asset args; do
  [ -x "$bin/fuzz_$t" ] && all_targets+=("$t")
done
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")

# Seeds: made once per state folder; the corpus grows from them and is kept.
if [ ! -d "$state/seeds" ]; then
  rm -rf "$state/seeds.tmp"
  bash scripts/make-fuzz-seeds.sh "$state/seeds.tmp" >/dev/null
  # Baked assets made by the asset writer (a small hand-built hierarchy, plain and compressed).
  [ -x "$bin/fuzz_asset_seeds" ] && "$bin/fuzz_asset_seeds" "$state/seeds.tmp/asset"
  mv "$state/seeds.tmp" "$state/seeds"
fi

max_len() {
  case $1 in
    gltf | asset) echo 16384 ;;
    hierarchy | args) echo 4096 ;;
    *) echo 65536 ;;
  esac
}
limits=(-timeout=1 -rss_limit_mb=2048 -malloc_limit_mb=1024)
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

failures=0

# Replays every seed and regression input (whole, no length limit) through its target.
replay() {
  local t=$1 files=() f
  for f in "$state/seeds/$t"/*; do [ -f "$f" ] && files+=("$f"); done
  [ ${#files[@]} -eq 0 ] && return 0
  if "$bin/fuzz_$t" "${limits[@]}" "${files[@]}" > "$state/logs/replay-$t.log" 2>&1; then
    echo "replay $t: ${#files[@]} inputs, no failure"
  else
    echo "replay $t: FAILED (log: $state/logs/replay-$t.log)"
    grep -E "ERROR|SUMMARY|invariant|Running:" "$state/logs/replay-$t.log" | tail -5
    return 1
  fi
}

# Is this timeout real? Replays it alone three times.
confirm_timeout() {
  local t=$1 file=$2 k
  for k in 1 2 3; do
    "$bin/fuzz_$t" "${limits[@]}" "$file" > /dev/null 2>&1 || return 0
  done
  return 1
}

# Fuzzes one target for the time or runs asked, in segments when unconfirmed timeouts occur.
fuzz_one() {
  local t=$1 corpus=$state/corpus/$1 art=$state/artifacts/$1 dict=() start now left seg=0 log execs total rc
  mkdir -p "$corpus" "$art" "$state/unconfirmed/$t"
  [ -n "$(ls -A "$corpus" 2>/dev/null)" ] || cp "$state/seeds/$t"/* "$corpus/" 2>/dev/null || true
  [ -f tests/fuzz/$t.dict ] && dict=(-dict=tests/fuzz/$t.dict)
  start=$(date +%s)
  local done_runs=0
  while :; do
    local budget=()
    if [ -n "$runs" ]; then
      left=$((runs - done_runs)); [ $left -le 0 ] && break; budget=(-runs=$left)
    else
      now=$(date +%s); left=$((time_s - (now - start))); [ $left -le 0 ] && break; budget=(-max_total_time=$left)
    fi
    seg=$((seg + 1))
    log=$state/logs/$t-$(date +%Y%m%d-%H%M%S)-$seg.log
    rc=0
    nice -n 19 "$bin/fuzz_$t" "${limits[@]}" -max_len="$(max_len "$t")" -print_final_stats=1 \
      -artifact_prefix="$art/" "${dict[@]}" "${budget[@]}" "$corpus" > "$log" 2>&1 || rc=$?
    execs=$(grep -a 'stat::number_of_executed_units' "$log" | tail -1 | awk '{print $2}')
    execs=${execs:-0}
    done_runs=$((done_runs + execs))
    total=$(( $(cat "$state/$t.execs" 2>/dev/null || echo 0) + execs ))
    echo "$total" > "$state/$t.execs"
    [ $rc -eq 0 ] && break
    # Stopped from outside (kill -INT): the count is recorded, the run ends here.
    if grep -aq 'libFuzzer: run interrupted' "$log"; then
      echo "fuzz $t: interrupted"
      break
    fi
    # A failure: a timeout that does not reproduce is set aside; anything else stops.
    local timeout_file
    timeout_file=$(ls -t "$art"/timeout-* 2>/dev/null | head -1 || true)
    if [ -n "$timeout_file" ] && grep -aq 'libFuzzer: timeout' "$log" && ! confirm_timeout "$t" "$timeout_file"; then
      mv "$timeout_file" "$state/unconfirmed/$t/"
      echo "fuzz $t: a timeout did not reproduce (machine load), set aside; going on"
      continue
    fi
    echo "fuzz $t: FAILURE (log: $log)"
    grep -aE "ERROR|SUMMARY|invariant|Test unit written" "$log" | tail -6
    return 1
  done
  local crashes units f
  # libFuzzer writes slow-unit-* for a unit that ran over 10 s of wall time and did not time out:
  # with -timeout=1 only a process stopped or starved of CPU does that. Set aside, like timeouts.
  for f in "$art"/slow-unit-*; do [ -f "$f" ] && mv "$f" "$state/unconfirmed/$t/"; done
  crashes=$(find "$art" -type f | wc -l)
  units=$(find "$corpus" -type f | wc -l)
  printf 'fuzz %-9s %12s execs this run, %12s in total (%s), corpus %6s files (%s), %s crash/hang artifacts, %s unconfirmed timeouts\n' \
    "$t" "$done_runs" "$(cat "$state/$t.execs")" "$state/$t.execs" "$units" "$(du -sh "$corpus" | cut -f1)" "$crashes" \
    "$(find "$state/unconfirmed/$t" -type f | wc -l)"
  [ "$crashes" -eq 0 ]
}

mkdir -p "$state/logs"
echo "== fuzz.sh: replaying seeds and the regression corpus"
for t in "${targets[@]}"; do replay "$t" || failures=$((failures + 1)); done

echo "== fuzz.sh: fuzzing ${targets[*]} (${runs:+$runs runs}${time_s:+$time_s s} each, $jobs at a time; state in $state)"
pids=()
for t in "${targets[@]}"; do
  fuzz_one "$t" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || failures=$((failures + 1)); done
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failures=$((failures + 1)); done

if [ $failures -ne 0 ]; then
  echo "== fuzz.sh: $failures failure(s)"
  exit 1
fi
echo "== fuzz.sh: no crash, leak, hang or sanitizer report"

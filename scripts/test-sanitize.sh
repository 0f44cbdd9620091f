#!/usr/bin/env bash
# The test suite built with AddressSanitizer and UndefinedBehaviorSanitizer. The real-model
# tests run in the Release job (scripts/test.sh); here the data folder is pointed at an empty
# one so they skip (which also checks that they skip cleanly) and the job stays short.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
FAS_BUILD_DIR=build-sanitize FAS_BUILD_TYPE=RelWithDebInfo bash scripts/build.sh \
  -DFAS_SANITIZE=address,undefined -DFAS_WERROR=ON -DFAS_BUILD_BENCH=OFF -DFAS_BUILD_EXAMPLES=OFF \
  -DFAS_DATA_DIR="$PWD/build-sanitize/no-data"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-sanitize --output-on-failure --parallel "$(nproc)"

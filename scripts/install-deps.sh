#!/usr/bin/env bash
# Installs everything fas needs on Debian 12, non-interactively. Safe to run again.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-dev           # sanitizer and fuzzer builds
  libtinygltf-dev nlohmann-json3-dev libstb-dev
  libglm-dev
  libmeshoptimizer-dev
  catch2
  libopenexr-dev libimath-dev
  libtinyobjloader-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all Debian packages present" >&2
fi

# Node packages of the asset checks (Khronos glTF-Validator, three.js, glTF-Transform),
# pinned by tests/js/package-lock.json. Node itself comes from Debian when it is missing.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "install-deps: installing nodejs npm" >&2
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends nodejs npm
fi
js_dir="$(cd "$(dirname "$0")/.." && pwd)/tests/js"
if [ -f "$js_dir/package-lock.json" ]; then
  stamp="$js_dir/node_modules/.fas-lock"
  if [ ! -f "$stamp" ] || ! cmp -s "$js_dir/package-lock.json" "$stamp"; then
    echo "install-deps: npm ci in tests/js" >&2
    (cd "$js_dir" && npm ci --no-audit --no-fund --loglevel=error)
    cp "$js_dir/package-lock.json" "$stamp"
  fi
fi

#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
FAS_BUILD_DIR=build bash scripts/build.sh -DFAS_WERROR=ON
ctest --test-dir build --output-on-failure --parallel "$(nproc)"

#!/usr/bin/env bash
# The README's first command: installs what is needed, builds fas, and bakes a real model.
#   bash scripts/setup.sh [INPUT] [OUTPUT]
# Defaults: the Stanford Bunny from ../shared/data, baked to out/bunny.glb with 5 levels.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
input=${1:-../shared/data/bunny/bun_zipper.ply}
output=${2:-out/bunny.glb}
mkdir -p "$(dirname "$output")"
build/baker/cli/fas-bake --info "$input"
build/baker/cli/fas-bake "$input" "$output" --levels 5 --report "${output%.*}.report.json"
echo "baked $input -> $output (report: ${output%.*}.report.json)"

#!/usr/bin/env bash
# CTest entry of the Node checks: bakes real models with fas-bake (.gltf, .glb, --compress) and
# runs check_assets.mjs on them (glTF-Validator, glTF-Transform + meshopt, three.js).
# usage: run.sh FAS_BAKE DATA_DIR WORK_DIR. Exits 77 (CTest: skipped) when the data is absent.
set -euo pipefail
bake=$1 data=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
sven="$data/standardcyborg_sven/Expected.ply"
bunny="$data/bunny/bun_zipper.ply"
if [ ! -f "$sven" ] || [ ! -f "$bunny" ]; then
  echo "skipped: test data not found under $data"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
"$bake" -q "$sven" "$work/sven.gltf"
"$bake" -q "$sven" "$work/sven.glb"
"$bake" -q --compress "$sven" "$work/sven_meshopt.glb"
"$bake" -q --compress "$bunny" "$work/bunny_meshopt.gltf"
"$bake" -q "$bunny" "$work/bunny.glb"
cd "$here"
node check_assets.mjs --reference "$work/sven.glb" "$work/sven.gltf" "$work/sven.glb" "$work/sven_meshopt.glb"
node check_assets.mjs --reference "$work/bunny.glb" "$work/bunny.glb" "$work/bunny_meshopt.gltf"

#!/usr/bin/env bash
# Builds the fuzz seed corpora in OUT_DIR/<target>/ (ply, pcd, gltf, obj, hierarchy, asset, args):
# the hand-made seeds of tests/fuzz/seeds/, the inputs of tests/regression/, and small slices of
# the real models in the data folder (default: ../shared/data beside the checkout), made here at
# run time and never stored in the repository. A slice is the model's header with its counts
# rewritten plus the first few hundred records, so the header stays consistent with the data.
#
#   scripts/make-fuzz-seeds.sh OUT_DIR [DATA_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:?usage: make-fuzz-seeds.sh OUT_DIR [DATA_DIR]}
data=${2:-$root/../shared/data}
mkdir -p "$out"/{ply,pcd,gltf,obj,hierarchy,asset,args}

# Hand-made seeds and regression inputs, by extension.
for dir in "$root/tests/fuzz/seeds"/* "$root/tests/regression"; do
  [ -d "$dir" ] || continue
  for f in "$dir"/*; do
    [ -f "$f" ] || continue
    case "$f" in
      *.ply) cp "$f" "$out/ply/" ;;
      *.pcd) cp "$f" "$out/pcd/" ;;
      *.gltf | *.glb) cp "$f" "$out/gltf/"; cp "$f" "$out/asset/" ;;
      *.obj) cp "$f" "$out/obj/" ;;
      *.hier) cp "$f" "$out/hierarchy/" ;;
      *.gltf+bin) cp "$f" "$out/asset/" ;;
      *.args) cp "$f" "$out/args/" ;;
    esac
  done
done

# The slices cut streams short with head, which ends the writer with SIGPIPE: expected here.
set +o pipefail

# Bytes of the header (through the end_header line).
header_bytes() {
  local offset
  offset=$(grep -a -b -m1 '^end_header' "$1" | cut -d: -f1)
  echo $((offset + 11))
}

# Record size of the vertex element of a binary PLY whose vertex properties are all scalars.
vertex_record_bytes() {
  head -c "$(header_bytes "$1")" "$1" | tr -d '\r' | awk '
    /^element / { in_vertex = ($2 == "vertex") }
    in_vertex && /^property / && $2 != "list" {
      t = $2
      if (t ~ /^(char|uchar|int8|uint8)$/) s += 1
      else if (t ~ /^(short|ushort|int16|uint16)$/) s += 2
      else if (t ~ /^(int|uint|float|int32|uint32|float32)$/) s += 4
      else if (t ~ /^(double|float64)$/) s += 8
    }
    END { print s }'
}

# Header with the vertex count set to $2 and every other element's count to $3.
rewrite_header() {
  head -c "$(header_bytes "$1")" "$1" |
    sed -E "s/^element vertex [0-9]+/element vertex $2/; /^element vertex/! s/^element ([A-Za-z_]+) [0-9]+/element \\1 $3/"
}

le32() {  # little-endian 32-bit integer as raw bytes
  local v=$(($1 & 0xffffffff))
  printf "\\$(printf %03o $((v & 255)))\\$(printf %03o $(((v >> 8) & 255)))\\$(printf %03o $(((v >> 16) & 255)))\\$(printf %03o $(((v >> 24) & 255)))"
}

# ASCII PLY: the first $3 vertex lines and the faces among the file's that use only them.
slice_ascii_ply() {
  local src=$1 dst=$2 n=$3 total faces
  total=$(head -c "$(header_bytes "$src")" "$src" | awk '/^element vertex/ { print $3 }')
  faces=$(mktemp)
  tail -c +"$(($(header_bytes "$src") + 1))" "$src" | tail -n +"$((total + 1))" |
    awk -v n="$n" 'NF > 1 { ok = 1; for (i = 2; i <= NF; ++i) if ($i + 0 >= n) ok = 0; if (ok) print }' | head -n 200 > "$faces"
  { rewrite_header "$src" "$n" "$(wc -l < "$faces")"
    tail -c +"$(($(header_bytes "$src") + 1))" "$src" | head -n "$n"
    cat "$faces"; } > "$dst"
  rm -f "$faces"
}

# Binary little-endian PLY: the first $3 vertex records, then $4 generated faces (uchar/int
# triangles) or one generated strip (int/int), matching the source's face element.
slice_binary_ply() {
  local src=$1 dst=$2 n=$3 kind=$4 rs k
  rs=$(vertex_record_bytes "$src")
  { case $kind in
      face) rewrite_header "$src" "$n" 20 ;;
      strip) rewrite_header "$src" "$n" 1 ;;
      none) rewrite_header "$src" "$n" 0 ;;
    esac
    tail -c +"$(($(header_bytes "$src") + 1))" "$src" | head -c $((n * rs))
    case $kind in
      face) for k in $(seq 0 19); do printf '\003'; le32 $k; le32 $((k + 1)); le32 $((k + 2)); done ;;
      strip) le32 12; for k in 0 1 2 3 4 -1 5 6 7 8 9 10; do le32 $k; done ;;
    esac; } > "$dst"
}

if [ -d "$data" ]; then
  d=$data
  [ -f "$d/bunny/bun_zipper.ply" ] && slice_ascii_ply "$d/bunny/bun_zipper.ply" "$out/ply/slice_bunny.ply" 300
  [ -f "$d/standardcyborg_sven/Expected.ply" ] && slice_ascii_ply "$d/standardcyborg_sven/Expected.ply" "$out/ply/slice_sven.ply" 200
  [ -f "$d/open3d_frag115/frag_115.ply" ] && slice_binary_ply "$d/open3d_frag115/frag_115.ply" "$out/ply/slice_frag115.ply" 200 face
  [ -f "$d/igea/igea.ply" ] && slice_binary_ply "$d/igea/igea.ply" "$out/ply/slice_igea.ply" 200 strip
  [ -f "$d/pcl_office1/office1.ply" ] && slice_binary_ply "$d/pcl_office1/office1.ply" "$out/ply/slice_office1.ply" 300 none
  if [ -f "$d/spot/spot_triangulated.obj" ]; then
    # The first 150 faces with the v and vt lines they use, renumbered in order of first use.
    awk '$1 == "v" { v[++nv] = $0; next }
         $1 == "vt" { t[++nt] = $0; next }
         $1 == "f" && nf < 150 {
           ++nf; line = "f"
           for (i = 2; i <= NF; ++i) {
             split($i, p, "/"); a = p[1] + 0; b = p[2] + 0
             if (!(a in mv)) { mv[a] = ++cv; ov[cv] = a }
             if (!(b in mt)) { mt[b] = ++ct; ot[ct] = b }
             line = line " " mv[a] "/" mt[b]
           }
           f[nf] = line
         }
         END { for (i = 1; i <= cv; ++i) print v[ov[i]]; for (i = 1; i <= ct; ++i) print t[ot[i]]
               for (i = 1; i <= nf; ++i) print f[i] }' \
      "$d/spot/spot_triangulated.obj" > "$out/obj/slice_spot.obj"
  fi
  # A whole small file; the fuzz runs cut inputs to -max_len, the replay reads it whole.
  [ -f "$d/duck/Duck.glb" ] && cp "$d/duck/Duck.glb" "$out/gltf/whole_duck.glb" && cp "$d/duck/Duck.glb" "$out/asset/whole_duck.glb"
else
  echo "make-fuzz-seeds: no data folder at $data: hand-made seeds only" >&2
fi

# Generated hostile inputs too large to store: a 5 MB comment line in a PLY header.
{ printf 'ply\nformat ascii 1.0\ncomment '; head -c $((5 * 1024 * 1024)) /dev/zero | tr '\0' 'x'
  printf '\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n'; } > "$out/ply/hostile_5mb_comment.ply"

# Hierarchy seeds (fuzz_hierarchy's own layout, see tests/fuzz/fuzz_hierarchy.cpp): built
# forests of a few shapes, and a raw view.
printf '\001\003\020\040\060\020\040\002\003\001\002\000\004\003\000\000\000\001\002\003\004\005\006\007\010\011\012' > "$out/hierarchy/built_small"
printf '\001\001\377\000\000\000\100\004\004\004\004\004\004\004\004\004\004\004\004\004\004\004\004\003\001\000\001\002\000\000\000\000\000' > "$out/hierarchy/built_deep"
printf '\000\001\000\000\000\001\000\000\000\001\000\000\000\001\000\000\000\000\000\000\000\001\000\377\377\377\377\001\000\000\000\000\000\001\000\000\000\000\000\001\000\000\000\000\000\001\000\000\000\000\000\004\000\000\000\000\000\000\000\000\000\000\000\000\000\200\077\000\000\000\000' > "$out/hierarchy/raw_one_node"

# Command lines for fuzz_args: arguments separated by NUL bytes.
printf 'in.ply\000out.glb' > "$out/args/bake_minimal"
printf 'in.obj\000out.gltf\000--levels\0004\000--alpha=0.25\000--order\000random\000--seed\00042\000--compress\000-q' > "$out/args/bake_options"
printf 'in.glb\000out.ply\000--ratios=1,0.5,0.125\000--threads=2\000--report\000r.json\000--texture\000t.png' > "$out/args/bake_ratios"
printf -- '--info\000in.ply\000--json' > "$out/args/info_json"
printf -- '--help' > "$out/args/help"
printf -- '--version' > "$out/args/version"
printf -- '--\000-in.ply\000-out.glb' > "$out/args/dashdash"

for t in ply pcd gltf obj hierarchy asset args; do
  echo "make-fuzz-seeds: $t: $(find "$out/$t" -type f | wc -l) seeds"
done

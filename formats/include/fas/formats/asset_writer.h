#pragma once
// Writer of baked assets (fas::BakedAsset): a multi-level glTF 2.0 point asset (.gltf + .bin,
// or .glb) with the whole hierarchy inside (vendor extension FAS_surfel_hierarchy), or one PLY
// per level. The byte layout is in docs/format.md. Output bytes depend only on the asset and the
// options: no timestamps, no paths, deterministic JSON key order and number formatting.

#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/asset.h"
#include "fas/formats/io.h"

namespace fas {

struct AssetWriteOptions {
  // EXT_meshopt_compression (required) on every bufferView, plus KHR_mesh_quantization on the
  // level meshes: positions int16 (dequantized by the LOD nodes' translation + scale),
  // normals 12-bit octahedral in int16 (meshopt filter OCTAHEDRAL), colors normalized uint16. The
  // hierarchy arrays are compressed losslessly.
  bool compress = false;
  // asset.generator; "" writes BakedAsset::generator.
  std::string generator;
};

// The glTF document and its binary buffer, before packing as .gltf + .bin or .glb.
// `bin_uri` is the buffer's uri in the JSON ("" for GLB, whose buffer 0 is the BIN chunk).
void buildGltf(std::string& out_json, std::vector<uint8_t>& out_bin, const BakedAsset& asset,
               const AssetWriteOptions& options, const std::string& bin_uri);

// A whole GLB file in memory.
void writeGlbToMemory(std::vector<uint8_t>& out, const BakedAsset& asset, const AssetWriteOptions& options);

// The files an output path stands for, in memory, chosen by its extension:
//   .gltf -> <path> and <stem>.bin beside it; .glb -> <path>; .ply -> <stem>_lod0.ply ... one
//   binary surfel PLY per level (finest first). Returns false with "<path>: <problem>" for any
//   other extension.
bool buildAssetFiles(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path,
                     const AssetWriteOptions& options, std::string& error);

// As buildAssetFiles, with the same bytes, except that the buffer of an uncompressed .gltf or
// .glb is not built in memory: the file's `stream` produces it from `asset` while
// writeFilesAtomic writes it, so `asset` must outlive that call. The writer's peak memory is
// then the asset alone (fas-bake on Igea: peak RSS 421 -> 281 MiB, docs/cli.md "Memory").
// A .glb over 4 GiB (GLB's 32-bit lengths) is refused with an error, in both functions.
bool buildAssetFilesStreamed(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path,
                             const AssetWriteOptions& options, std::string& error);

// buildAssetFilesStreamed + writeFilesAtomic: all files appear, or none (no partial output).
bool writeAsset(const std::string& path, const BakedAsset& asset, const AssetWriteOptions& options,
                std::string& error);

// The level files of a .ply output (asset_ply.cpp): <stem>_lod<l>.ply for every level.
void buildPlyLevelFiles(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path);

}  // namespace fas

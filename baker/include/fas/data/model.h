#pragma once
// fas::InputModel: what a reader in formats/ hands to the baker. Plain data, no IO, no algorithms.
//
// A model is either a triangle mesh (triangles not empty) or a point set (triangles empty).
// Readers apply node transforms, convert colors to linear RGB exactly once, and leave any
// attribute they did not find empty; the baker estimates what is missing (normals, radii) and
// samples textures.

#include <cstdint>
#include <string>
#include <vector>

namespace fas {

// An 8-bit RGBA image as stored in the file: color channels sRGB-encoded (glTF and PNG
// convention), rows top to bottom, so uv (0,0) is the top-left texel's corner.
struct Image {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4
};

struct Material {
  float base_color_factor[4] = {1.f, 1.f, 1.f, 1.f};  // linear, multiplies texture and vertex color
  int32_t base_color_image = -1;                      // index into InputModel::images, or -1
};

struct InputModel {
  std::vector<float> positions;  // 3 per vertex, model units
  std::vector<float> normals;    // empty, or 3 per vertex; may be unnormalized or zero (re-estimated)
  std::vector<float> colors;     // empty, or 3 per vertex, linear RGB in [0, 1]
  std::vector<float> radii;      // empty, or 1 per vertex (surfel files), > 0
  std::vector<float> uvs;        // empty, or 2 per vertex (glTF convention: v down)

  std::vector<uint32_t> triangles;           // 3 vertex indices per triangle; empty for point sets
  std::vector<uint32_t> triangle_materials;  // empty (all use material 0), or 1 per triangle
  std::vector<Material> materials;           // may be empty: no material
  std::vector<Image> images;

  // The sensor position of a single-view scan, when the file records one (a PCD depth frame's
  // VIEWPOINT). surfelize() orients estimated normals towards it unless told otherwise.
  bool has_viewpoint = false;
  float viewpoint[3] = {0.f, 0.f, 0.f};  // model units

  size_t vertexCount() const { return positions.size() / 3; }
  size_t triangleCount() const { return triangles.size() / 3; }
  bool isMesh() const { return !triangles.empty(); }
};

// What a reader saw, for `fas-bake --info` and the JSON report.
struct ReadReport {
  std::string format;          // "ply-ascii", "ply-binary-le", "ply-binary-be", "pcd-ascii", "pcd-binary",
                               // "pcd-binary-compressed", "gltf", "glb", "obj"
  uint64_t file_bytes = 0;
  uint64_t vertices = 0;       // as stored in the file
  uint64_t faces = 0;          // polygons or strips as stored in the file (before triangulation)
  uint64_t triangles = 0;      // after triangulation, degenerate ones dropped
  std::vector<std::string> attributes;  // attributes found, e.g. "position", "normal", "color", "radius", "uv", "texture"
  std::vector<std::string> warnings;    // record-level problems that were fixed, one line each
};

}  // namespace fas

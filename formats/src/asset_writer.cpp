// glTF 2.0 / GLB writer for baked assets (docs/format.md describes every byte). The JSON is
// built with nlohmann::ordered_json, so keys come out in insertion order and numbers in the
// library's shortest round-trip form: the same asset always gives the same bytes.
#include "fas/formats/asset_writer.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include "fas/runtime/hierarchy.h"

namespace fas {

namespace {

using Json = nlohmann::ordered_json;

constexpr int kFloat = 5126, kUnsignedInt = 5125, kShort = 5122, kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962;

// Float -> double for JSON: exact, so a reader gets the same float back.
double num(float v) { return double(v); }

// Fills elements [first, first + count) of a view at dst (count * stride bytes).
using FillView = std::function<void(size_t first, size_t count, uint8_t* dst)>;

// An uncompressed view recorded for streaming: where it starts in buffer 0 and how to fill it.
struct StreamedView {
  size_t offset, count, stride;
  FillView fill;
};

struct BinBuilder {
  bool compress = false;
  // Uncompressed only: views are recorded (`streamed`), not filled, and produced by
  // streamBuffer() while the file is written; `bin` stays empty.
  bool stream = false;
  std::vector<uint8_t> bin;      // buffer 0: the bytes in the file (unless streamed)
  size_t size = 0;               // buffer 0's length so far
  std::vector<StreamedView> streamed;
  size_t fallback_bytes = 0;     // buffer 1 (compress only): the decoded layout, no data
  Json views = Json::array();
  Json accessors = Json::array();

  size_t alignedSize() const { return (size + 3) & ~size_t(3); }
  void alignEnd() {
    size = alignedSize();
    if (!stream) bin.resize(size, 0);
  }

  // One bufferView of `count` elements of `stride` bytes copied from `data` (which, when
  // streamed, must outlive the write). Vertex views get byteStride + target.
  int addView(const void* data, size_t count, size_t stride, bool vertex, const char* filter = nullptr) {
    if (!compress)
      return addFilledView(count, stride, vertex, [data, stride](size_t first, size_t n, uint8_t* dst) {
        if (n) std::memcpy(dst, static_cast<const uint8_t*>(data) + first * stride, n * stride);
      });
    Json view = Json::object();
    const size_t bytes = count * stride;
    fallback_bytes = (fallback_bytes + 3) & ~size_t(3);
    view["buffer"] = 1;
    view["byteOffset"] = fallback_bytes;
    view["byteLength"] = bytes;
    view["byteStride"] = stride;  // required by EXT_meshopt_compression mode ATTRIBUTES
    if (vertex) view["target"] = kArrayBuffer;
    fallback_bytes += bytes;
    // Encoded straight into the buffer: room for the bound, then cut to what was used.
    alignEnd();
    const size_t offset = size;
    bin.resize(offset + meshopt_encodeVertexBufferBound(count, stride));
    const size_t encoded = meshopt_encodeVertexBuffer(bin.data() + offset, bin.size() - offset, data, count, stride);
    bin.resize(offset + encoded);
    size = bin.size();
    Json ext = Json::object();
    ext["buffer"] = 0;
    ext["byteOffset"] = offset;
    ext["byteLength"] = encoded;
    ext["byteStride"] = stride;
    ext["count"] = count;
    ext["mode"] = "ATTRIBUTES";
    if (filter) ext["filter"] = filter;
    view["extensions"]["EXT_meshopt_compression"] = ext;
    views.push_back(view);
    return int(views.size()) - 1;
  }

  // A view of `count` elements of `stride` bytes that `fill` writes: at once into `bin`, or
  // when streamed while the file is written, so that large attributes are written once and
  // never built in a temporary array and copied; compressed, into a temporary to encode.
  int addFilledView(size_t count, size_t stride, bool vertex, FillView fill) {
    if (compress) {
      std::vector<uint8_t> raw(count * stride);
      fill(0, count, raw.data());
      return addView(raw.data(), count, stride, vertex);
    }
    alignEnd();
    Json view = Json::object();
    view["buffer"] = 0;
    view["byteOffset"] = size;
    view["byteLength"] = count * stride;
    if (vertex) view["byteStride"] = stride;
    if (vertex) view["target"] = kArrayBuffer;
    views.push_back(view);
    if (stream) {
      streamed.push_back({size, count, stride, std::move(fill)});
    } else {
      bin.resize(size + count * stride);
      fill(0, count, bin.data() + size);
    }
    size += count * stride;
    return int(views.size()) - 1;
  }

  int addAccessor(int view, int component_type, bool normalized, const char* type, size_t count,
                  const Json& min = Json(), const Json& max = Json()) {
    Json a = Json::object();
    a["bufferView"] = view;
    a["componentType"] = component_type;
    if (normalized) a["normalized"] = true;
    a["count"] = count;
    a["type"] = type;
    if (!min.is_null()) a["min"] = min;
    if (!max.is_null()) a["max"] = max;
    accessors.push_back(a);
    return int(accessors.size()) - 1;
  }
};

// Unit normal as written: renormalized in double; a zero or non-finite normal becomes +z so
// that NORMAL is unit length everywhere, as glTF requires.
void unitNormal(float out[3], const float* n) {
  const double x = n[0], y = n[1], z = n[2];
  const double len = std::sqrt(x * x + y * y + z * z);
  if (!(len > 1e-30) || !std::isfinite(len)) {
    out[0] = 0.f, out[1] = 0.f, out[2] = 1.f;
    return;
  }
  out[0] = float(x / len), out[1] = float(y / len), out[2] = float(z / len);
}

float clamp01(float v) { return v > 0.f ? (v < 1.f ? v : 1.f) : 0.f; }

// Quantization grid shared by every level (KHR_mesh_quantization): q = round((p - center) / step),
// |q| <= 32767; the LOD nodes carry translation = center, scale = step.
struct Grid {
  float center[3] = {0.f, 0.f, 0.f};
  float step = 1.f;
};

Grid makeGrid(const SurfelCloud& pool) {
  Grid g;
  const size_t n = pool.size();
  if (n == 0) return g;
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = pool.positions[a];
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], pool.positions[3 * i + a]);
      hi[a] = std::max(hi[a], pool.positions[3 * i + a]);
    }
  double extent = 0.0;
  for (int a = 0; a < 3; ++a) {
    g.center[a] = float(0.5 * (double(lo[a]) + double(hi[a])));
    extent = std::max(extent, double(hi[a]) - double(lo[a]));
  }
  // 65532 rather than 65534 steps leaves room for the float rounding of center and step.
  g.step = extent > 0.0 ? float(extent / 65532.0) : 1.f;
  return g;
}

// The four vertex attributes of one point set (a level's points or the whole node pool).
struct Attributes {
  int position = -1, normal = -1, color = -1, radius = -1;
};

Attributes addPoints(BinBuilder& b, const SurfelCloud& pool, const uint32_t* nodes, size_t count,
                     bool quantize, const Grid& grid) {
  Attributes at;
  // By value: a streamed view's fill calls it after this function has returned.
  const SurfelCloud* cloud = &pool;
  auto node = [nodes, cloud](size_t i) -> size_t {
    (void)cloud;
    assert(!nodes || nodes[i] < cloud->size());
    return nodes ? nodes[i] : i;
  };
  if (!quantize) {
    // Lossless floats. Each attribute filled in place (while streamed, or into a temporary to
    // encode when compressed), one pass over the nodes each.
    float lo[3] = {0.f, 0.f, 0.f}, hi[3] = {0.f, 0.f, 0.f};
    for (size_t i = 0; i < count; ++i) {
      const float* p = &pool.positions[3 * node(i)];
      for (int a = 0; a < 3; ++a) {
        lo[a] = i ? std::min(lo[a], p[a]) : p[a];
        hi[a] = i ? std::max(hi[a], p[a]) : p[a];
      }
    }
    const int position = b.addFilledView(count, 12, true, [cloud, node](size_t first, size_t n, uint8_t* dst) {
      for (size_t i = 0; i < n; ++i) std::memcpy(dst + 12 * i, &cloud->positions[3 * node(first + i)], 12);
    });
    at.position = b.addAccessor(position, kFloat, false, "VEC3", count,
                                Json::array({num(lo[0]), num(lo[1]), num(lo[2])}),
                                Json::array({num(hi[0]), num(hi[1]), num(hi[2])}));
    const int normal = b.addFilledView(count, 12, true, [cloud, node](size_t first, size_t n, uint8_t* dst) {
      for (size_t i = 0; i < n; ++i) {
        float unit[3];
        unitNormal(unit, &cloud->normals[3 * node(first + i)]);
        std::memcpy(dst + 12 * i, unit, 12);
      }
    });
    at.normal = b.addAccessor(normal, kFloat, false, "VEC3", count);
    const int color = b.addFilledView(count, 12, true, [cloud, node](size_t first, size_t n, uint8_t* dst) {
      for (size_t i = 0; i < n; ++i) {
        const float* c = &cloud->colors[3 * node(first + i)];
        const float clamped[3] = {clamp01(c[0]), clamp01(c[1]), clamp01(c[2])};
        std::memcpy(dst + 12 * i, clamped, 12);
      }
    });
    at.color = b.addAccessor(color, kFloat, false, "VEC3", count);
    const int radius = b.addFilledView(count, 4, true, [cloud, node](size_t first, size_t n, uint8_t* dst) {
      for (size_t i = 0; i < n; ++i) std::memcpy(dst + 4 * i, &cloud->radii[node(first + i)], 4);
    });
    at.radius = b.addAccessor(radius, kFloat, false, "SCALAR", count);
    return at;
  }
  std::vector<int16_t> pos(4 * count, 0);
  std::vector<float> nrm4(4 * count, 0.f);
  std::vector<int16_t> nrm(4 * count, 0);
  std::vector<uint16_t> col(4 * count, 0);
  std::vector<float> rad(count);
  int lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t i = 0; i < count; ++i) {
    const size_t s = node(i);
    for (int a = 0; a < 3; ++a) {
      const double q = std::round((double(pool.positions[3 * s + a]) - grid.center[a]) / grid.step);
      const int qi = int(std::clamp(q, -32767.0, 32767.0));
      pos[4 * i + a] = int16_t(qi);
      lo[a] = i ? std::min(lo[a], qi) : qi;
      hi[a] = i ? std::max(hi[a], qi) : qi;
      col[4 * i + a] = uint16_t(std::lround(clamp01(pool.colors[3 * s + a]) * 65535.f));
    }
    unitNormal(&nrm4[4 * i], &pool.normals[3 * s]);
    rad[i] = pool.radii[s];
  }
  // 12 of 16 bits: under 0.05 degrees of error, and the unused low bits compress away.
  if (count) meshopt_encodeFilterOct(nrm.data(), count, 8, 12, nrm4.data());
  at.position = b.addAccessor(b.addView(pos.data(), count, 8, true), kShort, false, "VEC3", count,
                              Json::array({lo[0], lo[1], lo[2]}), Json::array({hi[0], hi[1], hi[2]}));
  at.normal = b.addAccessor(b.addView(nrm.data(), count, 8, true, "OCTAHEDRAL"), kShort, true, "VEC3", count);
  at.color = b.addAccessor(b.addView(col.data(), count, 8, true), kUnsignedShort, true, "VEC3", count);
  at.radius = b.addAccessor(b.addView(rad.data(), count, 4, true), kFloat, false, "SCALAR", count);
  return at;
}

Json attributeObject(const Attributes& at) {
  Json j = Json::object();
  j["POSITION"] = at.position;
  j["NORMAL"] = at.normal;
  j["COLOR_0"] = at.color;
  j["_RADIUS"] = at.radius;
  return j;
}

int addScalars(BinBuilder& b, const std::vector<uint32_t>& v) {
  return b.addAccessor(b.addView(v.data(), v.size(), 4, false), kUnsignedInt, false, "SCALAR", v.size());
}

// The glTF document of `asset`, its buffer 0 made (or, streamed, recorded) by `b`.
std::string buildDocument(BinBuilder& b, const BakedAsset& asset, const AssetWriteOptions& options,
                          const std::string& bin_uri) {
  const size_t level_count = asset.levels.size();
  // The buffer's size without compression (an upper bound with it, nearly): reserved once, so
  // that appending 100+ MB does not copy it on every doubling (a tenth of a large bake's time).
  if (!b.stream) {
    size_t level_points = 0;
    for (const BakedLevel& level : asset.levels) level_points += level.nodes.size();
    const size_t views = 5 * level_count + 10;  // each padded by at most 3 bytes
    // A level point: 40 B of attributes and its 4 B index; a node: 40 B of attributes, five
    // 4 B arrays and a 16 B sphere.
    b.bin.reserve(44 * level_points + 76 * asset.parent.size() + 4 * views);
  }
  const Grid grid = makeGrid(asset.pool);

  Json meshes = Json::array(), nodes = Json::array();
  std::vector<Json> level_extras(level_count);
  for (size_t l = 0; l < level_count; ++l) {
    const BakedLevel& level = asset.levels[l];
    const Attributes at = addPoints(b, asset.pool, level.nodes.data(), level.nodes.size(), options.compress, grid);
    Json extras = Json::object();
    extras["fas_geometric_error"] = num(level.geometric_error);
    extras["fas_ratio"] = level.ratio;
    extras["fas_count"] = level.nodes.size();
    level_extras[l] = extras;

    Json prim = Json::object();
    prim["attributes"] = attributeObject(at);
    prim["mode"] = 0;
    Json mesh = Json::object();
    mesh["name"] = "LOD" + std::to_string(l);
    mesh["primitives"] = Json::array({prim});
    mesh["extras"] = extras;
    meshes.push_back(mesh);

    Json node = Json::object();
    node["name"] = "LOD" + std::to_string(l);
    node["mesh"] = l;
    if (options.compress) {
      node["translation"] = Json::array({num(grid.center[0]), num(grid.center[1]), num(grid.center[2])});
      node["scale"] = Json::array({num(grid.step), num(grid.step), num(grid.step)});
    }
    nodes.push_back(node);
  }
  if (level_count > 1) {
    Json ids = Json::array();
    Json coverage = Json::array();
    for (size_t l = 1; l < level_count; ++l) ids.push_back(l);
    for (size_t l = 0; l < level_count; ++l) coverage.push_back(num(asset.levels[l].screen_coverage));
    nodes[0]["extensions"]["MSFT_lod"]["ids"] = ids;
    Json extras = Json::object();
    extras["MSFT_screencoverage"] = coverage;
    for (auto& [k, v] : level_extras[0].items()) extras[k] = v;
    level_extras[0] = extras;
  }
  for (size_t l = 0; l < level_count; ++l) nodes[l]["extras"] = level_extras[l];

  // The hierarchy: node pool surfels (lossless floats), links, errors, bounds, level cuts.
  Json h = Json::object();
  h["version"] = rt::kHierarchyVersion;
  h["nodeCount"] = asset.parent.size();
  h["leafCount"] = asset.leaf_count;
  h["rootCount"] = asset.root_count;
  h["attributes"] = attributeObject(addPoints(b, asset.pool, nullptr, asset.pool.size(), false, grid));
  h["parent"] = addScalars(b, asset.parent);
  h["firstChild"] = addScalars(b, asset.first_child);
  h["childCount"] = addScalars(b, asset.child_count);
  h["step"] = addScalars(b, asset.step);
  h["error"] = b.addAccessor(b.addView(asset.error.data(), asset.error.size(), 4, false), kFloat, false,
                             "SCALAR", asset.error.size());
  h["bounds"] = b.addAccessor(b.addView(asset.bounds.data(), asset.bounds.size() / 4, 16, false), kFloat,
                              false, "VEC4", asset.bounds.size() / 4);
  Json levels = Json::array();
  for (size_t l = 0; l < level_count; ++l) {
    const BakedLevel& level = asset.levels[l];
    Json j = Json::object();
    j["node"] = l;
    j["nodes"] = addScalars(b, level.nodes);
    j["count"] = level.nodes.size();
    j["ratio"] = level.ratio;
    j["geometricError"] = num(level.geometric_error);
    j["screenCoverage"] = num(level.screen_coverage);
    levels.push_back(j);
  }
  h["levels"] = levels;
  b.alignEnd();

  Json doc = Json::object();
  Json asset_info = Json::object();
  asset_info["version"] = "2.0";
  asset_info["generator"] = options.generator.empty() ? asset.generator : options.generator;
  doc["asset"] = asset_info;
  Json used = Json::array({"FAS_surfel_hierarchy"});
  if (level_count > 1) used.push_back("MSFT_lod");
  if (options.compress) {
    used.push_back("EXT_meshopt_compression");
    used.push_back("KHR_mesh_quantization");
    doc["extensionsUsed"] = used;
    doc["extensionsRequired"] = Json::array({"EXT_meshopt_compression", "KHR_mesh_quantization"});
  } else {
    doc["extensionsUsed"] = used;
  }
  doc["extensions"]["FAS_surfel_hierarchy"] = h;
  doc["scene"] = 0;
  doc["scenes"] = Json::array({Json::object({{"nodes", Json::array({0})}})});
  doc["nodes"] = nodes;
  doc["meshes"] = meshes;
  doc["accessors"] = b.accessors;
  doc["bufferViews"] = b.views;
  Json buffers = Json::array();
  Json buffer0 = Json::object();
  if (!bin_uri.empty()) buffer0["uri"] = bin_uri;
  buffer0["byteLength"] = b.size;
  buffers.push_back(buffer0);
  if (options.compress) {
    // The decoded layout; no data: the extension is required, so no fallback is stored.
    Json fallback = Json::object();
    fallback["byteLength"] = std::max<size_t>(4, (b.fallback_bytes + 3) & ~size_t(3));
    fallback["extensions"]["EXT_meshopt_compression"]["fallback"] = true;
    buffers.push_back(fallback);
  }
  doc["buffers"] = buffers;

  return doc.dump(bin_uri.empty() ? -1 : 1, ' ', false, Json::error_handler_t::replace);
}

// Buffer 0 of a streamed builder, produced view by view through a 1 MiB buffer (zeros between
// views and up to the aligned end), as the memory builder would have filled it.
std::function<bool(const ByteWriter&)> streamBuffer(BinBuilder&& b) {
  return [views = std::move(b.streamed), size = b.size](const ByteWriter& write) {
    static const uint8_t kZeros[4] = {0, 0, 0, 0};
    std::vector<uint8_t> chunk;
    size_t at = 0;
    for (const StreamedView& v : views) {
      if (v.offset > at && !write(kZeros, v.offset - at)) return false;
      const size_t per = std::max<size_t>(1, (size_t(1) << 20) / v.stride);
      for (size_t first = 0; first < v.count; first += per) {
        const size_t n = std::min(per, v.count - first);
        chunk.resize(n * v.stride);
        v.fill(first, n, chunk.data());
        if (!write(chunk.data(), chunk.size())) return false;
      }
      at = v.offset + v.count * v.stride;
    }
    return size <= at || write(kZeros, size - at);
  };
}

// A GLB's header, JSON chunk and BIN chunk header, for a BIN payload of bin_bytes (a multiple
// of 4) that follows.
std::vector<uint8_t> glbHead(std::string json, size_t bin_bytes) {
  json.resize((json.size() + 3) & ~size_t(3), ' ');
  const uint32_t total = uint32_t(12 + 8 + json.size() + 8 + bin_bytes);
  std::vector<uint8_t> head;
  head.reserve(12 + 8 + json.size() + 8);
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) head.push_back(uint8_t(v >> (8 * i)));
  };
  u32(0x46546C67u);  // "glTF"
  u32(2);
  u32(total);
  u32(uint32_t(json.size()));
  u32(0x4E4F534Au);  // "JSON"
  head.insert(head.end(), json.begin(), json.end());
  u32(uint32_t(bin_bytes));
  u32(0x004E4942u);  // "BIN\0"
  return head;
}

}  // namespace

void buildGltf(std::string& out_json, std::vector<uint8_t>& out_bin, const BakedAsset& asset,
               const AssetWriteOptions& options, const std::string& bin_uri) {
  BinBuilder b;
  b.compress = options.compress;
  out_json = buildDocument(b, asset, options, bin_uri);
  out_bin = std::move(b.bin);
}

namespace {

// A GLB as two parts: `head` (header, JSON chunk, BIN chunk header) and `bin` (the BIN chunk's
// payload, padded), so that a file writer need not copy the buffer behind the header.
void buildGlbParts(std::vector<uint8_t>& head, std::vector<uint8_t>& bin, const BakedAsset& asset,
                   const AssetWriteOptions& options) {
  std::string json;
  buildGltf(json, bin, asset, options, "");
  bin.resize((bin.size() + 3) & ~size_t(3), 0);
  head = glbHead(std::move(json), bin.size());
}

}  // namespace

void writeGlbToMemory(std::vector<uint8_t>& out, const BakedAsset& asset, const AssetWriteOptions& options) {
  std::vector<uint8_t> bin;
  buildGlbParts(out, bin, asset, options);
  out.insert(out.end(), bin.begin(), bin.end());
}

namespace {

// "dir/name.gltf" -> "dir/name"; "name" part alone -> "name".
std::string stem(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  return dot == std::string::npos || (slash != std::string::npos && dot < slash) ? path : path.substr(0, dot);
}

std::string baseName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A file name as a relative URI reference: everything but RFC 3986's unreserved characters
// percent-encoded, so names with spaces or '#' stay valid glTF uris.
std::string uriEncode(const std::string& name) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : name) {
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' ||
        c == '_' || c == '~') {
      out.push_back(char(c));
    } else {
      out.push_back('%');
      out.push_back(hex[c >> 4]);
      out.push_back(hex[c & 15]);
    }
  }
  return out;
}

}  // namespace

namespace {

bool assetFiles(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path,
                const AssetWriteOptions& options, bool stream, std::string& error) {
  out.clear();
  const std::string ext = fileExtension(path);
  // A compressed buffer is built in memory: the JSON, written first, holds the encoded sizes.
  stream = stream && !options.compress;
  if (ext == ".glb" && stream) {
    BinBuilder b;
    b.stream = true;
    std::string json = buildDocument(b, asset, options, "");
    out.push_back({path, glbHead(std::move(json), b.alignedSize())});
    out.back().stream_size = b.alignedSize();
    out.back().stream = streamBuffer(std::move(b));
  } else if (ext == ".glb") {
    out.push_back({path, {}});
    buildGlbParts(out.back().bytes, out.back().tail, asset, options);
  } else if (ext == ".gltf") {
    const std::string bin_path = stem(path) + ".bin";
    const std::string uri = uriEncode(baseName(bin_path));
    std::string json;
    OutputFile bin{bin_path, {}};
    if (stream) {
      BinBuilder b;
      b.stream = true;
      json = buildDocument(b, asset, options, uri);
      bin.stream_size = b.size;
      bin.stream = streamBuffer(std::move(b));
    } else {
      buildGltf(json, bin.bytes, asset, options, uri);
    }
    json.push_back('\n');
    // The .bin first: writeFilesAtomic renames in order, so the .gltf that references it appears last.
    out.push_back(std::move(bin));
    out.push_back({path, std::vector<uint8_t>(json.begin(), json.end())});
  } else if (ext == ".ply") {
    buildPlyLevelFiles(out, asset, path);
    return true;
  } else {
    error = path + ": unsupported output format \"" + ext + "\" (use .gltf, .glb or .ply)";
    return false;
  }
  // GLB stores its lengths in 32 bits (glTF 2.0, "Binary glTF Layout"): a larger one would be
  // written with wrapped lengths, unreadable.
  if (ext == ".glb" && out[0].size() > 0xffffffffu) {
    error = path + ": the asset is " + std::to_string(out[0].size()) +
            " bytes, over GLB's 4 GiB limit (write .gltf, whose .bin has no such limit)";
    out.clear();
    return false;
  }
  return true;
}

}  // namespace

bool buildAssetFiles(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path,
                     const AssetWriteOptions& options, std::string& error) {
  return assetFiles(out, asset, path, options, false, error);
}

bool buildAssetFilesStreamed(std::vector<OutputFile>& out, const BakedAsset& asset, const std::string& path,
                             const AssetWriteOptions& options, std::string& error) {
  return assetFiles(out, asset, path, options, true, error);
}

bool writeAsset(const std::string& path, const BakedAsset& asset, const AssetWriteOptions& options,
                std::string& error) {
  std::vector<OutputFile> files;
  if (!buildAssetFilesStreamed(files, asset, path, options, error)) return false;
  return writeFilesAtomic(files, error);
}

}  // namespace fas

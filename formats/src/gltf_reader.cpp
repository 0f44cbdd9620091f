// glTF 2.0 / GLB input (tinygltf): triangle meshes with node transforms applied, or POINTS
// primitives as a point set. See docs/inputs.md "glTF / GLB" for what is read and how.
//
// tinygltf parses the JSON and loads buffers and images; it trusts a few numbers it should not
// (chunk lengths of a GLB, bufferView ranges of images), so this file checks the GLB container
// and the buffer / bufferView table itself before handing the bytes over, and checks every
// accessor, index and node reference on the parsed model. tinygltf can throw (nlohmann::json);
// everything is caught here and turned into the one-line "<name>: <problem>".
#include "fas/formats/gltf_reader.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "fas/formats/image.h"
#include "fas/formats/io.h"

namespace fas {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the glTF reader reads little-endian buffers with memcpy");

using Json = nlohmann::json;

constexpr uint32_t kGlbMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;     // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;      // "BIN\0"
constexpr int kMaxJsonDepth = 128;              // deeper nesting is hostile, not glTF
constexpr uint64_t kMaxUnbackedCount = 1u << 24;  // elements of an accessor with no bufferView
constexpr uint64_t kUnbackedPerByte = 64;          // ... and at most this many per byte of the file
constexpr uint64_t kMaxVertices = 0xffffffffull;  // vertex indices are uint32

// Extensions fas reads or can safely ignore when a file marks them required.
constexpr std::string_view kSupportedRequired[] = {
    "KHR_mesh_quantization",  // integer / normalized attribute types: read by readAttribute
    "KHR_texture_transform",  // applied to the base color UVs
    "KHR_materials_unlit",    // only the base color is read anyway
    "KHR_materials_pbrSpecularGlossiness",  // its diffuse color and texture are the base color
};

// ---------------------------------------------------------------------------------------------
// Small error helper: every problem is one line, prefixed with the input's name by the caller.

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string& problem) { throw Failure(problem); }

std::string firstLine(const std::string& text) {
  size_t begin = 0;
  while (begin < text.size() && (text[begin] == '\n' || text[begin] == ' ')) ++begin;
  size_t end = text.find('\n', begin);
  if (end == std::string::npos) end = text.size();
  std::string line = text.substr(begin, end - begin);
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '.'))
    line.pop_back();
  return line;
}

// ---------------------------------------------------------------------------------------------
// GLB container.

struct GlbView {
  const uint8_t* json = nullptr;
  size_t json_size = 0;
  const uint8_t* bin = nullptr;  // nullptr: no BIN chunk
  size_t bin_size = 0;
  size_t length = 0;             // bytes covered by the header's length field
};

uint32_t readU32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

// Checks every length in the container against the bytes actually present. tinygltf's own check
// misses the 8-byte chunk header of the BIN chunk, so a lying BIN length would read past the end.
GlbView parseGlb(const uint8_t* data, size_t size, ReadReport& report) {
  if (size < 12) fail("truncated GLB: " + std::to_string(size) + " bytes, the header alone is 12");
  const uint32_t version = readU32(data + 4);
  const uint32_t length = readU32(data + 8);
  if (version != 2) fail("GLB container version " + std::to_string(version) + " (only version 2 is supported)");
  if (length > size)
    fail("truncated GLB: the header says " + std::to_string(length) + " bytes but the file has " +
         std::to_string(size));
  if (length < 20) fail("GLB header length " + std::to_string(length) + " leaves no room for the JSON chunk");
  if (length < size)
    report.warnings.push_back("ignored " + std::to_string(size - length) +
                              " bytes after the end of the GLB (its header says " + std::to_string(length) + ")");
  GlbView view;
  view.length = length;
  size_t offset = 12;
  int chunk = 0;
  while (offset < length) {
    if (length - offset < 8)
      fail("truncated GLB: chunk " + std::to_string(chunk) + " header needs 8 bytes at offset " +
           std::to_string(offset) + ", only " + std::to_string(length - offset) + " remain");
    const uint32_t chunk_length = readU32(data + offset);
    const uint32_t chunk_type = readU32(data + offset + 4);
    if (uint64_t(chunk_length) > uint64_t(length - offset - 8))
      fail("truncated GLB: chunk " + std::to_string(chunk) + " declares " + std::to_string(chunk_length) +
           " bytes but only " + std::to_string(length - offset - 8) + " remain");
    const uint8_t* payload = data + offset + 8;
    if (chunk == 0) {
      if (chunk_type != kChunkJson) fail("GLB: the first chunk is not the JSON chunk");
      if (chunk_length == 0) fail("GLB: the JSON chunk is empty");
      view.json = payload;
      view.json_size = chunk_length;
    } else if (chunk == 1 && chunk_type == kChunkBin) {
      // tinygltf requires the BIN chunk right after the JSON chunk with a length that is a
      // multiple of 4, as the spec does.
      if (chunk_length % 4 != 0)
        fail("GLB: BIN chunk length " + std::to_string(chunk_length) + " is not a multiple of 4");
      if (view.json_size % 4 != 0)
        report.warnings.push_back("GLB JSON chunk length " + std::to_string(view.json_size) +
                                  " is not a multiple of 4 (read anyway)");
      view.bin = payload;
      view.bin_size = chunk_length;
    } else if (chunk_type == kChunkBin) {
      fail("GLB: a BIN chunk that is not the second chunk");
    }
    // Other chunk types are skipped, as the spec asks.
    offset += 8 + size_t(chunk_length);
    ++chunk;
  }
  return view;
}

// ---------------------------------------------------------------------------------------------
// JSON pre-check: what tinygltf would otherwise use unchecked.

uint64_t unsignedField(const Json& object, const char* key, uint64_t fallback, const std::string& where,
                       bool required = false) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) fail(where + ": missing '" + key + "'");
    return fallback;
  }
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<int64_t>() >= 0))
    fail(where + ": '" + key + "' is not a non-negative integer");
  return it->get<uint64_t>();
}

void precheckJson(const Json& root, const GlbView* glb) {
  if (!root.is_object()) fail("not a glTF file (the JSON is not an object)");
  const auto asset = root.find("asset");
  if (asset == root.end() || !asset->is_object())
    fail("not a glTF 2.0 file (no 'asset' object)");
  const auto version = asset->find("version");
  if (version == asset->end() || !version->is_string()) fail("not a glTF 2.0 file (no asset.version)");
  const std::string v = version->get<std::string>();
  if (v.rfind("2.", 0) != 0) fail("glTF version " + printableText(v) + " is not supported (only glTF 2.x)");

  if (const auto req = root.find("extensionsRequired"); req != root.end()) {
    if (!req->is_array()) fail("'extensionsRequired' is not an array");
    for (const Json& e : *req) {
      if (!e.is_string()) fail("'extensionsRequired' holds a non-string");
      const std::string name = e.get<std::string>();
      if (std::find(std::begin(kSupportedRequired), std::end(kSupportedRequired), name) !=
          std::end(kSupportedRequired))
        continue;
      std::string hint;
      if (name == "KHR_draco_mesh_compression" || name == "EXT_meshopt_compression" ||
          name == "KHR_meshopt_compression")
        hint = " (compressed geometry: decompress the file first)";
      else if (name == "KHR_texture_basisu" || name == "EXT_texture_webp" || name == "MSFT_texture_dds")
        hint = " (only PNG and JPEG textures are read)";
      fail("requires extension " + printableText(name) + ", which is not supported" + hint);
    }
  }

  std::vector<uint64_t> buffer_lengths;
  if (const auto buffers = root.find("buffers"); buffers != root.end()) {
    if (!buffers->is_array()) fail("'buffers' is not an array");
    for (size_t i = 0; i < buffers->size(); ++i) {
      const Json& b = (*buffers)[i];
      const std::string where = "buffer " + std::to_string(i);
      if (!b.is_object()) fail(where + " is not an object");
      const uint64_t length = unsignedField(b, "byteLength", 0, where, true);
      if (length == 0) fail(where + " has byteLength 0 (glTF requires at least 1)");
      const bool has_uri = b.contains("uri");
      if (!has_uri) {
        if (!glb) fail(where + " has no uri (only a GLB may have a buffer without one)");
        if (i != 0) fail(where + " has no uri; only buffer 0 may refer to the GLB BIN chunk");
        if (!glb->bin) fail("buffer 0 refers to the GLB BIN chunk, but the file has none");
        if (length > glb->bin_size)
          fail("buffer 0 declares " + std::to_string(length) + " bytes but the GLB BIN chunk holds " +
               std::to_string(glb->bin_size));
      }
      buffer_lengths.push_back(length);
    }
  }
  if (const auto views = root.find("bufferViews"); views != root.end()) {
    if (!views->is_array()) fail("'bufferViews' is not an array");
    for (size_t i = 0; i < views->size(); ++i) {
      const Json& bv = (*views)[i];
      const std::string where = "bufferView " + std::to_string(i);
      if (!bv.is_object()) fail(where + " is not an object");
      const uint64_t buffer = unsignedField(bv, "buffer", 0, where, true);
      const uint64_t offset = unsignedField(bv, "byteOffset", 0, where);
      const uint64_t length = unsignedField(bv, "byteLength", 0, where, true);
      if (length == 0) fail(where + " has byteLength 0 (glTF requires at least 1)");
      if (buffer >= buffer_lengths.size())
        fail(where + " refers to buffer " + std::to_string(buffer) + ", but there are " +
             std::to_string(buffer_lengths.size()));
      if (offset > buffer_lengths[buffer] || length > buffer_lengths[buffer] - offset)
        fail(where + " (byteOffset " + std::to_string(offset) + ", byteLength " + std::to_string(length) +
             ") lies outside buffer " + std::to_string(buffer) + " (" +
             std::to_string(buffer_lengths[buffer]) + " bytes)");
      const uint64_t stride = unsignedField(bv, "byteStride", 0, where);
      if (bv.contains("byteStride") && (stride < 4 || stride > 252 || stride % 4 != 0))
        fail(where + ": byteStride " + std::to_string(stride) + " is not a multiple of 4 in [4, 252]");
    }
  }
}

// Parses the JSON with a depth limit; nlohmann's message without its "[json.exception...]" tag.
Json parseJson(const uint8_t* text, size_t size) {
  Json::parser_callback_t limit_depth = [](int depth, Json::parse_event_t, Json&) {
    if (depth > kMaxJsonDepth) fail("invalid glTF JSON: nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    return true;
  };
  try {
    return Json::parse(text, text + size, limit_depth);
  } catch (const Json::exception& e) {
    std::string what = e.what();
    if (const size_t tag = what.find("] "); what.rfind("[json.exception", 0) == 0 && tag != std::string::npos)
      what = what.substr(tag + 2);
    fail("invalid glTF JSON: " + what);
  }
}

// ---------------------------------------------------------------------------------------------
// tinygltf callbacks: external files only inside the input's folder, images kept undecoded.

struct FileAccess {
  std::string prefix;  // base dir joined as tinygltf joins it ("dir/")
  std::vector<std::string> refused;
};

bool isContained(const std::string& relative) {
  if (relative.empty() || relative[0] == '/' || relative[0] == '\\') return false;
  size_t begin = 0;
  while (begin <= relative.size()) {
    size_t end = relative.find_first_of("/\\", begin);
    if (end == std::string::npos) end = relative.size();
    if (relative.compare(begin, end - begin, "..") == 0 && end - begin == 2) return false;
    begin = end + 1;
  }
  return true;
}

// tinygltf looks for a file in the base dir and then in "."; only the base dir is allowed.
bool fileAllowed(const std::string& path, FileAccess& access) {
  if (path.compare(0, access.prefix.size(), access.prefix) != 0) return false;
  const std::string relative = path.substr(access.prefix.size());
  if (!isContained(relative)) {
    access.refused.push_back(relative);
    return false;
  }
  return true;
}

bool fsFileExists(const std::string& path, void* user) {
  auto& access = *static_cast<FileAccess*>(user);
  if (!fileAllowed(path, access)) return false;
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string fsExpandFilePath(const std::string& path, void*) { return path; }  // no ~ or $VAR

bool fsReadWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto& access = *static_cast<FileAccess*>(user);
  if (!fileAllowed(path, access)) {
    if (err) *err += "outside the glTF's folder";
    return false;
  }
  std::string error;
  if (!readFileBytes(path, *out, error)) {
    if (err) *err += error;
    return false;
  }
  return true;
}

bool fsWriteWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "the glTF reader never writes files";
  return false;
}

struct ImageBytes {
  std::vector<std::vector<uint8_t>> encoded;  // per glTF image; empty when not loaded
};

// Keeps the encoded bytes; only images a material uses are decoded, and with fas's own checks.
bool keepImageBytes(tinygltf::Image*, const int image_idx, std::string*, std::string*, int, int,
                    const unsigned char* bytes, int size, void* user) {
  auto& images = *static_cast<ImageBytes*>(user);
  if (image_idx < 0) return false;
  if (images.encoded.size() <= size_t(image_idx)) images.encoded.resize(size_t(image_idx) + 1);
  images.encoded[size_t(image_idx)].assign(bytes, bytes + std::max(size, 0));
  return true;
}

// ---------------------------------------------------------------------------------------------
// Accessors.

int componentSize(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

int componentCount(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    default: return 0;  // matrices are never vertex attributes fas reads
  }
}

const char* typeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown";
  }
}

// One component as a float; normalized integers map to [0, 1] or [-1, 1] as the glTF spec says.
float readComponent(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(float(v) / 127.f, -1.f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? float(*p) / 255.f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(float(v) / 32767.f, -1.f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? float(v) / 65535.f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? float(std::max(double(v) / 2147483647.0, -1.0)) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? float(double(v) / 4294967295.0) : float(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

uint32_t readIndexValue(const uint8_t* p, int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

class Reader {
 public:
  Reader(const tinygltf::Model& gltf, ImageBytes& image_bytes, InputModel& model, ReadReport& report)
      : gltf_(gltf), image_bytes_(image_bytes), model_(model), report_(report) {}

  void run();

 private:
  struct Instance {
    int node;
    int mesh;
    std::array<double, 16> world;  // column-major, as glTF
  };
  struct MaterialInfo {
    bool resolved = false;
    bool textured = false;
    int texcoord = 0;
    bool has_transform = false;
    double uv_matrix[6] = {1, 0, 0, 0, 1, 0};  // row-major 2x3: u' = m0 u + m1 v + m2
    int gltf_image = -1;  // decoded only when a triangle primitive uses the texture
    std::string what;
    Material material;  // base_color_image filled by modelMaterial
  };

  // Source bytes of `count` elements of `element_size` bytes (plus stride) for accessor `index`.
  struct Span {
    const uint8_t* base = nullptr;  // nullptr: no bufferView (all zeros before sparse)
    size_t stride = 0;
  };

  const tinygltf::Accessor& accessor(int index, const std::string& what) const;
  Span locate(const tinygltf::Accessor& acc, int index, size_t element_size, const std::string& what) const;
  void readAttribute(int index, const std::string& what, std::initializer_list<int> allowed_types,
                     std::vector<float>& out, int& components) const;
  void readIndices(int index, const std::string& what, std::vector<uint32_t>& out) const;
  // The primitive's indices, each checked against its n vertices; 0 .. n-1 without an accessor.
  void primitiveIndices(const tinygltf::Primitive& prim, const std::string& what, size_t n,
                        std::vector<uint32_t>& out) const;
  void collectInstances(std::vector<Instance>& instances);
  MaterialInfo& materialInfo(int material);
  int32_t modelImage(int image, const std::string& what);
  int32_t modelMaterial(int material, bool textured);
  void readTriangles(const Instance& inst, int prim_index, bool want_normals, bool want_colors, bool want_uvs);
  void readPoints(const Instance& inst, int prim_index, bool want_normals, bool want_colors, bool want_radii);

  std::string primName(int mesh, int prim) const {
    std::string s = "mesh " + std::to_string(mesh);
    if (!gltf_.meshes[size_t(mesh)].name.empty()) s += " ('" + gltf_.meshes[size_t(mesh)].name + "')";
    return s + " primitive " + std::to_string(prim);
  }

  const tinygltf::Model& gltf_;
  ImageBytes& image_bytes_;
  InputModel& model_;
  ReadReport& report_;
  std::vector<MaterialInfo> material_infos_;
  std::vector<int32_t> image_map_;        // glTF image -> model image, -1 when not decoded yet
  std::vector<int32_t> material_map_;     // 2 * (glTF material + 1) + textured -> model material
  uint64_t dropped_degenerate_ = 0;
  uint64_t zeroed_normals_ = 0;
  uint64_t clamped_colors_ = 0;
};

const tinygltf::Accessor& Reader::accessor(int index, const std::string& what) const {
  if (index < 0 || size_t(index) >= gltf_.accessors.size())
    fail(what + ": accessor " + std::to_string(index) + " does not exist (the file has " +
         std::to_string(gltf_.accessors.size()) + ")");
  return gltf_.accessors[size_t(index)];
}

Reader::Span Reader::locate(const tinygltf::Accessor& acc, int index, size_t element_size,
                            const std::string& what) const {
  const std::string where = what + " (accessor " + std::to_string(index) + ")";
  Span span;
  if (acc.bufferView < 0) {
    // Elements without a bufferView are zeros that cost no bytes. Fuzzing showed a 250-byte file
    // with three such accessors of 2^24 elements taking seconds and hundreds of MB (and handing
    // the baker 16 M points), so they are also limited by the file's size.
    const uint64_t limit = std::min<uint64_t>(kMaxUnbackedCount, kUnbackedPerByte * report_.file_bytes + 65536);
    if (uint64_t(acc.count) > limit)
      fail(where + ": " + std::to_string(acc.count) + " elements without a bufferView (at most " +
           std::to_string(limit) + " for a file of " + std::to_string(report_.file_bytes) + " bytes)");
    return span;
  }
  if (size_t(acc.bufferView) >= gltf_.bufferViews.size())
    fail(where + ": bufferView " + std::to_string(acc.bufferView) + " does not exist");
  const tinygltf::BufferView& bv = gltf_.bufferViews[size_t(acc.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= gltf_.buffers.size())
    fail(where + ": buffer " + std::to_string(bv.buffer) + " does not exist");
  const tinygltf::Buffer& buffer = gltf_.buffers[size_t(bv.buffer)];
  if (bv.byteOffset > buffer.data.size() || bv.byteLength > buffer.data.size() - bv.byteOffset)
    fail(where + ": bufferView " + std::to_string(acc.bufferView) + " lies outside its buffer");
  span.stride = bv.byteStride ? bv.byteStride : element_size;
  if (span.stride < element_size)
    fail(where + ": byteStride " + std::to_string(span.stride) + " is smaller than an element (" +
         std::to_string(element_size) + " bytes)");
  if (acc.count > 0) {
    const uint64_t last = uint64_t(acc.byteOffset) + uint64_t(acc.count - 1) * span.stride + element_size;
    if (acc.byteOffset > bv.byteLength || uint64_t(acc.count - 1) > (uint64_t(1) << 40) || last > bv.byteLength)
      fail(where + ": " + std::to_string(acc.count) + " elements from byteOffset " +
           std::to_string(acc.byteOffset) + " run past the end of bufferView " +
           std::to_string(acc.bufferView) + " (" + std::to_string(bv.byteLength) + " bytes)");
  }
  span.base = buffer.data.data() + bv.byteOffset + acc.byteOffset;
  return span;
}

void Reader::readAttribute(int index, const std::string& what, std::initializer_list<int> allowed_types,
                           std::vector<float>& out, int& components) const {
  const tinygltf::Accessor& acc = accessor(index, what);
  const std::string where = what + " (accessor " + std::to_string(index) + ")";
  if (std::find(allowed_types.begin(), allowed_types.end(), acc.type) == allowed_types.end())
    fail(where + ": type " + typeName(acc.type) + " is not allowed here");
  const int csize = componentSize(acc.componentType);
  if (csize == 0) fail(where + ": componentType " + std::to_string(acc.componentType) + " is not supported");
  components = componentCount(acc.type);
  const size_t element_size = size_t(csize) * size_t(components);
  const Span span = locate(acc, index, element_size, what);
  const size_t count = acc.count;
  out.assign(count * size_t(components), 0.f);
  if (span.base) {
    for (size_t i = 0; i < count; ++i) {
      const uint8_t* p = span.base + i * span.stride;
      for (int c = 0; c < components; ++c)
        out[i * size_t(components) + size_t(c)] = readComponent(p + size_t(c) * size_t(csize), acc.componentType, acc.normalized);
    }
  }
  if (acc.sparse.isSparse) {
    const auto& sp = acc.sparse;
    if (sp.count < 0 || size_t(sp.count) > count)
      fail(where + ": sparse count " + std::to_string(sp.count) + " exceeds the accessor's " + std::to_string(count));
    const int isize = componentSize(sp.indices.componentType);
    if (isize == 0 || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_BYTE || sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_SHORT ||
        sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_INT)
      fail(where + ": sparse indices must be unsigned integers");
    auto sparseBytes = [&](int view, int offset, size_t bytes, const char* part) -> const uint8_t* {
      if (view < 0 || size_t(view) >= gltf_.bufferViews.size())
        fail(where + ": sparse " + part + " bufferView " + std::to_string(view) + " does not exist");
      const tinygltf::BufferView& bv = gltf_.bufferViews[size_t(view)];
      if (bv.buffer < 0 || size_t(bv.buffer) >= gltf_.buffers.size()) fail(where + ": sparse " + part + " buffer does not exist");
      const tinygltf::Buffer& buffer = gltf_.buffers[size_t(bv.buffer)];
      if (offset < 0 || bv.byteOffset > buffer.data.size() || bv.byteLength > buffer.data.size() - bv.byteOffset ||
          uint64_t(offset) + bytes > bv.byteLength)
        fail(where + ": sparse " + part + " run past the end of bufferView " + std::to_string(view));
      return buffer.data.data() + bv.byteOffset + size_t(offset);
    };
    const size_t n = size_t(sp.count);
    const uint8_t* indices = sparseBytes(sp.indices.bufferView, sp.indices.byteOffset, n * size_t(isize), "indices");
    const uint8_t* values = sparseBytes(sp.values.bufferView, sp.values.byteOffset, n * element_size, "values");
    for (size_t k = 0; k < n; ++k) {
      const uint32_t target = readIndexValue(indices + k * size_t(isize), sp.indices.componentType);
      if (target >= count)
        fail(where + ": sparse index " + std::to_string(target) + " is out of range (" + std::to_string(count) + " elements)");
      for (int c = 0; c < components; ++c)
        out[size_t(target) * size_t(components) + size_t(c)] =
            readComponent(values + k * element_size + size_t(c) * size_t(csize), acc.componentType, acc.normalized);
    }
  }
}

void Reader::readIndices(int index, const std::string& what, std::vector<uint32_t>& out) const {
  const tinygltf::Accessor& acc = accessor(index, what);
  const std::string where = what + " (accessor " + std::to_string(index) + ")";
  if (acc.type != TINYGLTF_TYPE_SCALAR) fail(where + ": indices must be SCALAR, not " + typeName(acc.type));
  if (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    fail(where + ": indices must be unsigned byte, short or int (componentType " + std::to_string(acc.componentType) + ")");
  if (acc.sparse.isSparse) fail(where + ": sparse index accessors are not supported");
  const size_t csize = size_t(componentSize(acc.componentType));
  const Span span = locate(acc, index, csize, what);
  out.assign(acc.count, 0u);
  if (!span.base) return;
  for (size_t i = 0; i < acc.count; ++i) out[i] = readIndexValue(span.base + i * span.stride, acc.componentType);
}

void Reader::primitiveIndices(const tinygltf::Primitive& prim, const std::string& what, size_t n,
                              std::vector<uint32_t>& out) const {
  if (prim.indices < 0) {
    out.resize(n);
    for (size_t k = 0; k < n; ++k) out[k] = uint32_t(k);
    return;
  }
  readIndices(prim.indices, what + " indices", out);
  for (size_t k = 0; k < out.size(); ++k)
    if (out[k] >= n)
      fail(what + ": index " + std::to_string(k) + " is " + std::to_string(out[k]) +
           ", out of range (the primitive has " + std::to_string(n) + " vertices)");
}

// ---------------------------------------------------------------------------------------------
// Node tree.

using Mat4 = std::array<double, 16>;  // column-major

Mat4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[size_t(k * 4 + row)] * b[size_t(c * 4 + k)];
      r[size_t(c * 4 + row)] = s;
    }
  return r;
}

Mat4 localMatrix(const tinygltf::Node& node, const std::string& where) {
  auto finite = [&](const std::vector<double>& v, const char* field) {
    for (double x : v)
      if (!std::isfinite(x)) fail(where + ": " + field + " is not finite");
  };
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) fail(where + ": matrix has " + std::to_string(node.matrix.size()) + " numbers (expected 16)");
    finite(node.matrix, "matrix");
    Mat4 m;
    std::copy(node.matrix.begin(), node.matrix.end(), m.begin());
    return m;
  }
  double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
  if (!node.translation.empty()) {
    if (node.translation.size() != 3) fail(where + ": translation does not have 3 numbers");
    finite(node.translation, "translation");
    std::copy(node.translation.begin(), node.translation.end(), t);
  }
  if (!node.rotation.empty()) {
    if (node.rotation.size() != 4) fail(where + ": rotation does not have 4 numbers");
    finite(node.rotation, "rotation");
    std::copy(node.rotation.begin(), node.rotation.end(), q);
    // The spec asks for a unit quaternion; normalizing keeps a slightly off one from scaling.
    const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (len == 0) fail(where + ": rotation is a zero quaternion");
    for (double& x : q) x /= len;
  }
  if (!node.scale.empty()) {
    if (node.scale.size() != 3) fail(where + ": scale does not have 3 numbers");
    finite(node.scale, "scale");
    std::copy(node.scale.begin(), node.scale.end(), s);
  }
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  // Rotation matrix of the unit quaternion, columns scaled by s, then the translation column.
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                       2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                       2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
  Mat4 m{};
  for (int c = 0; c < 3; ++c)
    for (int row = 0; row < 3; ++row) m[size_t(c * 4 + row)] = r[c * 3 + row] * s[c];
  m[12] = t[0];
  m[13] = t[1];
  m[14] = t[2];
  m[15] = 1;
  return m;
}

void Reader::collectInstances(std::vector<Instance>& instances) {
  const size_t node_count = gltf_.nodes.size();
  std::vector<int> roots;
  if (!gltf_.scenes.empty()) {
    int scene = gltf_.defaultScene >= 0 ? gltf_.defaultScene : 0;
    if (size_t(scene) >= gltf_.scenes.size())
      fail("default scene " + std::to_string(scene) + " does not exist (the file has " +
           std::to_string(gltf_.scenes.size()) + ")");
    roots = gltf_.scenes[size_t(scene)].nodes;
  } else {
    // No scene: every node that is nobody's child, in index order.
    std::vector<uint8_t> is_child(node_count, 0);
    for (const tinygltf::Node& n : gltf_.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < node_count) is_child[size_t(c)] = 1;
    for (size_t i = 0; i < node_count; ++i)
      if (!is_child[i]) roots.push_back(int(i));
  }
  std::vector<uint8_t> visited(node_count, 0);
  struct Item {
    int node;
    Mat4 parent;
  };
  std::vector<Item> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, identity()});
  // Depth first, children in file order: a defined order for the merged vertex arrays.
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    if (item.node < 0 || size_t(item.node) >= node_count)
      fail("node " + std::to_string(item.node) + " does not exist (the file has " + std::to_string(node_count) + ")");
    if (visited[size_t(item.node)])
      fail("node " + std::to_string(item.node) + " is reached twice in the node tree (a cycle, or a node with two parents)");
    visited[size_t(item.node)] = 1;
    const tinygltf::Node& node = gltf_.nodes[size_t(item.node)];
    const Mat4 world = multiply(item.parent, localMatrix(node, "node " + std::to_string(item.node)));
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= gltf_.meshes.size())
        fail("node " + std::to_string(item.node) + " refers to mesh " + std::to_string(node.mesh) + ", which does not exist");
      instances.push_back({item.node, node.mesh, world});
    }
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back({*c, world});
  }
  if (instances.empty() && node_count == 0) {
    // Meshes but no node at all: not placed in any scene, but clearly the content. Read them
    // untransformed rather than refusing the file.
    for (size_t m = 0; m < gltf_.meshes.size(); ++m) instances.push_back({-1, int(m), identity()});
    if (!instances.empty())
      report_.warnings.push_back("the file has meshes but no nodes: meshes read untransformed");
  }
}

// ---------------------------------------------------------------------------------------------
// Materials and images.

int32_t Reader::modelImage(int image, const std::string& what) {
  if (image_map_.empty()) image_map_.assign(gltf_.images.size(), -1);
  if (image_map_[size_t(image)] >= 0) return image_map_[size_t(image)];
  const tinygltf::Image& img = gltf_.images[size_t(image)];
  std::string label = "image " + std::to_string(image);
  if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) label += " ('" + img.uri + "')";
  const bool have = size_t(image) < image_bytes_.encoded.size() && !image_bytes_.encoded[size_t(image)].empty();
  if (!have) {
    if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0)
      fail(what + ": " + label + ": file not found beside the glTF (or outside its folder)");
    fail(what + ": " + label + ": no image data");
  }
  Image decoded;
  std::string error;
  const std::vector<uint8_t>& bytes = image_bytes_.encoded[size_t(image)];
  if (!decodeImage(bytes.data(), bytes.size(), label, decoded, error)) fail(what + ": " + error);
  image_map_[size_t(image)] = int32_t(model_.images.size());
  model_.images.push_back(std::move(decoded));
  return image_map_[size_t(image)];
}

Reader::MaterialInfo& Reader::materialInfo(int material) {
  if (material < -1 || (material >= 0 && size_t(material) >= gltf_.materials.size()))
    fail("material " + std::to_string(material) + " does not exist (the file has " +
         std::to_string(gltf_.materials.size()) + ")");
  if (material_infos_.empty()) material_infos_.resize(gltf_.materials.size() + 1);
  MaterialInfo& info = material_infos_[size_t(material + 1)];  // slot 0: no material
  if (info.resolved) return info;
  info.resolved = true;
  if (material < 0) return info;
  const std::string what = "material " + std::to_string(material) +
                           (gltf_.materials[size_t(material)].name.empty() ? "" : " ('" + gltf_.materials[size_t(material)].name + "')");
  const tinygltf::Material& src = gltf_.materials[size_t(material)];
  const tinygltf::PbrMetallicRoughness& pbr = src.pbrMetallicRoughness;
  // KHR_materials_pbrSpecularGlossiness (older exporters) supersedes metallic-roughness when
  // present; its diffuse color and texture are the base color.
  const auto spec_gloss = src.extensions.find("KHR_materials_pbrSpecularGlossiness");
  const bool use_spec_gloss = spec_gloss != src.extensions.end() && spec_gloss->second.IsObject();
  std::vector<double> factor = pbr.baseColorFactor;
  int tex_index = pbr.baseColorTexture.index;
  int tex_coord = pbr.baseColorTexture.texCoord;
  const tinygltf::Value* transform = nullptr;
  if (auto ext = pbr.baseColorTexture.extensions.find("KHR_texture_transform"); ext != pbr.baseColorTexture.extensions.end())
    transform = &ext->second;
  if (use_spec_gloss) {
    const tinygltf::Value& sg = spec_gloss->second;
    factor = {1, 1, 1, 1};
    tex_index = -1;
    tex_coord = 0;
    transform = nullptr;
    if (sg.Has("diffuseFactor")) {
      const tinygltf::Value& f = sg.Get("diffuseFactor");
      if (!f.IsArray() || f.ArrayLen() != 4) fail(what + ": KHR_materials_pbrSpecularGlossiness.diffuseFactor is malformed");
      for (int c = 0; c < 4; ++c) {
        if (!f.Get(c).IsNumber()) fail(what + ": KHR_materials_pbrSpecularGlossiness.diffuseFactor is malformed");
        factor[size_t(c)] = f.Get(c).GetNumberAsDouble();
      }
    }
    if (sg.Has("diffuseTexture") && sg.Get("diffuseTexture").IsObject()) {
      const tinygltf::Value& t = sg.Get("diffuseTexture");
      if (!t.Has("index") || !t.Get("index").IsNumber()) fail(what + ": KHR_materials_pbrSpecularGlossiness.diffuseTexture has no index");
      tex_index = t.Get("index").GetNumberAsInt();
      if (t.Has("texCoord") && t.Get("texCoord").IsNumber()) tex_coord = t.Get("texCoord").GetNumberAsInt();
      if (t.Has("extensions") && t.Get("extensions").Has("KHR_texture_transform"))
        transform = &t.Get("extensions").Get("KHR_texture_transform");
    }
  }
  if (factor.size() == 4) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(factor[size_t(c)])) fail(what + ": baseColorFactor is not finite");
      info.material.base_color_factor[c] = float(std::clamp(factor[size_t(c)], 0.0, 1.0));
    }
  }
  if (tex_index < 0) return info;
  if (size_t(tex_index) >= gltf_.textures.size()) fail(what + ": texture " + std::to_string(tex_index) + " does not exist");
  const tinygltf::Texture& texture = gltf_.textures[size_t(tex_index)];
  if (texture.source < 0) {
    report_.warnings.push_back(what + ": base color texture has no PNG/JPEG source (only an extension image): texture ignored");
    return info;
  }
  if (size_t(texture.source) >= gltf_.images.size())
    fail(what + ": texture " + std::to_string(tex_index) + " refers to image " + std::to_string(texture.source) + ", which does not exist");
  info.texcoord = std::max(tex_coord, 0);
  if (transform && transform->IsObject()) {
    const tinygltf::Value& v = *transform;
    double offset[2] = {0, 0}, scale[2] = {1, 1}, rotation = 0;
    auto numbers = [&](const char* key, double* dst, size_t n) {
      if (!v.Has(key)) return;
      const tinygltf::Value& a = v.Get(key);
      if (!a.IsArray() || a.ArrayLen() != n) fail(what + ": KHR_texture_transform." + key + " is malformed");
      for (size_t i = 0; i < n; ++i) {
        if (!a.Get(int(i)).IsNumber()) fail(what + ": KHR_texture_transform." + key + " is malformed");
        dst[i] = a.Get(int(i)).GetNumberAsDouble();
      }
    };
    numbers("offset", offset, 2);
    numbers("scale", scale, 2);
    if (v.Has("rotation") && v.Get("rotation").IsNumber()) rotation = v.Get("rotation").GetNumberAsDouble();
    if (v.Has("texCoord") && v.Get("texCoord").IsNumber()) info.texcoord = std::max(v.Get("texCoord").GetNumberAsInt(), 0);
    if (!std::isfinite(offset[0] + offset[1] + scale[0] + scale[1] + rotation))
      fail(what + ": KHR_texture_transform is not finite");
    // The extension's matrix T * R * S, with R = [cos sin; -sin cos].
    const double c = std::cos(rotation), s = std::sin(rotation);
    info.uv_matrix[0] = c * scale[0];
    info.uv_matrix[1] = s * scale[1];
    info.uv_matrix[2] = offset[0];
    info.uv_matrix[3] = -s * scale[0];
    info.uv_matrix[4] = c * scale[1];
    info.uv_matrix[5] = offset[1];
    info.has_transform = true;
  }
  info.gltf_image = texture.source;
  info.what = what;
  info.textured = true;
  return info;
}

int32_t Reader::modelMaterial(int material, bool textured) {
  const MaterialInfo& info = materialInfo(material);  // checks the index before it is used as a key
  if (material_map_.empty()) material_map_.assign(2 * (gltf_.materials.size() + 1), -1);
  const size_t key = 2 * size_t(material + 1) + (textured ? 1 : 0);
  if (material_map_[key] < 0) {
    Material m = info.material;
    m.base_color_image = textured ? modelImage(info.gltf_image, info.what) : -1;
    material_map_[key] = int32_t(model_.materials.size());
    model_.materials.push_back(m);
  }
  return material_map_[key];
}

// ---------------------------------------------------------------------------------------------
// Primitives.

struct Transform {
  double m[12];       // 3x4 row-major: p' = M p + t
  double n[9];        // inverse transpose of the 3x3 part, row-major
  bool flips = false;  // negative determinant: triangle winding reverses
  bool singular = false;
  double radius_scale = 1;  // cube root of |det|: a uniform stand-in for the scale of a radius
};

Transform makeTransform(const Mat4& w) {
  Transform t;
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 4; ++c) t.m[row * 4 + c] = w[size_t(c * 4 + row)];
  const double a = t.m[0], b = t.m[1], c = t.m[2], d = t.m[4], e = t.m[5], f = t.m[6], g = t.m[8], h = t.m[9], i = t.m[10];
  const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  t.flips = det < 0;
  t.radius_scale = std::cbrt(std::fabs(det));
  if (!(std::fabs(det) > 1e-300) || !std::isfinite(det)) {
    t.singular = true;
    return t;
  }
  // Inverse transpose = cofactor matrix / det.
  const double cof[9] = {e * i - f * h, -(d * i - f * g), d * h - e * g,
                         -(b * i - c * h), a * i - c * g, -(a * h - b * g),
                         b * f - c * e, -(a * f - c * d), a * e - b * d};
  for (int k = 0; k < 9; ++k) t.n[k] = cof[k] / det;
  return t;
}

// Appends the transformed position of one vertex. Fuzzing found that finite positions under a
// finite but huge node scale (1e30 on two nested nodes) overflow float to Inf; that is an
// error here rather than an Inf handed to the baker.
void pushTransformed(std::vector<float>& out, const Transform& xf, const float* p, size_t k, const std::string& what) {
  const double x = p[0], y = p[1], z = p[2];
  for (int r = 0; r < 3; ++r) {
    const float value = float(xf.m[r * 4] * x + xf.m[r * 4 + 1] * y + xf.m[r * 4 + 2] * z + xf.m[r * 4 + 3]);
    if (!std::isfinite(value))
      fail(what + ": POSITION of vertex " + std::to_string(k) + " is not finite after the node transform (it overflows float)");
    out.push_back(value);
  }
}

void Reader::readTriangles(const Instance& inst, int prim_index, bool want_normals, bool want_colors, bool want_uvs) {
  const tinygltf::Primitive& prim = gltf_.meshes[size_t(inst.mesh)].primitives[size_t(prim_index)];
  const std::string what = primName(inst.mesh, prim_index);
  const Transform xf = makeTransform(inst.world);

  const auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) fail(what + ": no POSITION attribute");
  std::vector<float> positions;
  int comps = 0;
  readAttribute(pos_it->second, what + " POSITION", {TINYGLTF_TYPE_VEC3}, positions, comps);
  const size_t n = positions.size() / 3;
  for (size_t v = 0; v < 3 * n; ++v)
    if (!std::isfinite(positions[v])) fail(what + ": POSITION of vertex " + std::to_string(v / 3) + " is not finite (NaN or Inf)");
  const size_t base = model_.vertexCount();
  if (base + n > kMaxVertices) fail("more than 4 294 967 295 vertices");

  auto checkCount = [&](const std::vector<float>& values, int components, const char* attr) {
    if (values.size() != n * size_t(components))
      fail(what + ": " + attr + " has " + std::to_string(values.size() / size_t(components)) + " elements but POSITION has " + std::to_string(n));
  };

  // Material and which UV set its texture uses.
  MaterialInfo& info = materialInfo(prim.material);
  bool textured = info.textured;
  std::vector<float> uvs;
  if (textured) {
    const std::string set = "TEXCOORD_" + std::to_string(info.texcoord);
    const auto uv_it = prim.attributes.find(set);
    if (uv_it == prim.attributes.end()) {
      report_.warnings.push_back(what + ": its material's texture uses " + set + ", which the primitive lacks: texture not applied");
      textured = false;
    } else {
      readAttribute(uv_it->second, what + " " + set, {TINYGLTF_TYPE_VEC2}, uvs, comps);
      checkCount(uvs, 2, set.c_str());
      for (size_t k = 0; k < uvs.size(); ++k)
        if (!std::isfinite(uvs[k])) fail(what + ": " + set + " of vertex " + std::to_string(k / 2) + " is not finite");
      if (info.has_transform)
        for (size_t k = 0; k < n; ++k) {
          const double u = uvs[2 * k], v = uvs[2 * k + 1];
          uvs[2 * k] = float(info.uv_matrix[0] * u + info.uv_matrix[1] * v + info.uv_matrix[2]);
          uvs[2 * k + 1] = float(info.uv_matrix[3] * u + info.uv_matrix[4] * v + info.uv_matrix[5]);
        }
    }
  }
  const int32_t material = modelMaterial(prim.material, textured);

  for (size_t k = 0; k < n; ++k)
    pushTransformed(model_.positions, xf, &positions[3 * k], k, what);
  if (want_normals) {
    const auto it = prim.attributes.find("NORMAL");
    std::vector<float> normals;
    if (it != prim.attributes.end()) {
      readAttribute(it->second, what + " NORMAL", {TINYGLTF_TYPE_VEC3}, normals, comps);
      checkCount(normals, 3, "NORMAL");
    } else {
      normals.assign(3 * n, 0.f);  // zero: the baker re-estimates it
    }
    for (size_t k = 0; k < n; ++k) {
      double v[3] = {normals[3 * k], normals[3 * k + 1], normals[3 * k + 2]};
      double out[3] = {0, 0, 0};
      if (std::isfinite(v[0] + v[1] + v[2]) && !xf.singular) {
        for (int r = 0; r < 3; ++r) out[r] = xf.n[r * 3] * v[0] + xf.n[r * 3 + 1] * v[1] + xf.n[r * 3 + 2] * v[2];
        const double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
        if (len > 0 && std::isfinite(len))
          for (double& c : out) c /= len;
        else
          out[0] = out[1] = out[2] = 0;
      } else if (it != prim.attributes.end()) {
        ++zeroed_normals_;
      }
      for (double c : out) model_.normals.push_back(float(c));
    }
  }
  if (want_colors) {
    const auto it = prim.attributes.find("COLOR_0");
    if (it != prim.attributes.end()) {
      std::vector<float> colors;
      readAttribute(it->second, what + " COLOR_0", {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, colors, comps);
      checkCount(colors, comps, "COLOR_0");
      // glTF vertex colors are linear already: no transfer function, alpha dropped.
      for (size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) {
          const float value = colors[k * size_t(comps) + size_t(c)];
          if (!std::isfinite(value)) fail(what + ": COLOR_0 of vertex " + std::to_string(k) + " is not finite");
          if (value < 0.f || value > 1.f) ++clamped_colors_;
          model_.colors.push_back(std::clamp(value, 0.f, 1.f));
        }
    } else {
      model_.colors.insert(model_.colors.end(), 3 * n, 1.f);  // white: the material color alone
    }
  }
  if (want_uvs) {
    if (textured)
      model_.uvs.insert(model_.uvs.end(), uvs.begin(), uvs.end());
    else
      model_.uvs.insert(model_.uvs.end(), 2 * n, 0.f);
  }

  std::vector<uint32_t> indices;
  primitiveIndices(prim, what, n, indices);
  const size_t m = indices.size();
  auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) {
      ++dropped_degenerate_;
      return;
    }
    if (xf.flips) std::swap(b, c);
    model_.triangles.push_back(uint32_t(base) + a);
    model_.triangles.push_back(uint32_t(base) + b);
    model_.triangles.push_back(uint32_t(base) + c);
    model_.triangle_materials.push_back(uint32_t(material));
  };
  if (prim.mode == TINYGLTF_MODE_TRIANGLES || prim.mode == -1) {
    if (m % 3 != 0)
      report_.warnings.push_back(what + ": " + std::to_string(m) + " indices is not a multiple of 3: last " +
                                 std::to_string(m % 3) + " ignored");
    for (size_t k = 0; k + 3 <= m; k += 3) emit(indices[k], indices[k + 1], indices[k + 2]);
    report_.faces += m / 3;
  } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    // Triangle k of a strip: (k, k+1, k+2) for even k, (k+1, k, k+2) for odd k (consistent winding).
    for (size_t k = 0; k + 2 < m; ++k) {
      if (k % 2 == 0)
        emit(indices[k], indices[k + 1], indices[k + 2]);
      else
        emit(indices[k + 1], indices[k], indices[k + 2]);
    }
    report_.faces += 1;
  } else {  // fan: (k+1, k+2, 0), as the spec writes it
    for (size_t k = 0; k + 2 < m; ++k) emit(indices[k + 1], indices[k + 2], indices[0]);
    report_.faces += 1;
  }
  report_.vertices += n;
}

void Reader::readPoints(const Instance& inst, int prim_index, bool want_normals, bool want_colors, bool want_radii) {
  const tinygltf::Primitive& prim = gltf_.meshes[size_t(inst.mesh)].primitives[size_t(prim_index)];
  const std::string what = primName(inst.mesh, prim_index);
  const Transform xf = makeTransform(inst.world);
  const auto pos_it = prim.attributes.find("POSITION");
  if (pos_it == prim.attributes.end()) fail(what + ": no POSITION attribute");
  std::vector<float> positions, normals, colors, radii;
  int comps = 0, color_comps = 3;
  readAttribute(pos_it->second, what + " POSITION", {TINYGLTF_TYPE_VEC3}, positions, comps);
  const size_t n = positions.size() / 3;
  auto checkCount = [&](const std::vector<float>& values, int components, const char* attr) {
    if (values.size() != n * size_t(components))
      fail(what + ": " + attr + " has " + std::to_string(values.size() / size_t(components)) + " elements but POSITION has " + std::to_string(n));
  };
  const auto normal_it = prim.attributes.find("NORMAL");
  if (want_normals && normal_it != prim.attributes.end()) {
    readAttribute(normal_it->second, what + " NORMAL", {TINYGLTF_TYPE_VEC3}, normals, comps);
    checkCount(normals, 3, "NORMAL");
  }
  const auto color_it = prim.attributes.find("COLOR_0");
  if (want_colors && color_it != prim.attributes.end()) {
    readAttribute(color_it->second, what + " COLOR_0", {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, colors, color_comps);
    checkCount(colors, color_comps, "COLOR_0");
  }
  if (want_radii) {
    readAttribute(prim.attributes.at("_RADIUS"), what + " _RADIUS", {TINYGLTF_TYPE_SCALAR}, radii, comps);
    checkCount(radii, 1, "_RADIUS");
  }
  // Indexed points select (and may repeat) vertices; unindexed ones use every vertex.
  std::vector<uint32_t> order;
  primitiveIndices(prim, what, n, order);
  if (model_.vertexCount() + order.size() > kMaxVertices) fail("more than 4 294 967 295 points");
  for (uint32_t k : order) {
    const double x = positions[3 * k], y = positions[3 * k + 1], z = positions[3 * k + 2];
    if (!std::isfinite(x + y + z)) fail(what + ": POSITION of vertex " + std::to_string(k) + " is not finite (NaN or Inf)");
    pushTransformed(model_.positions, xf, &positions[3 * k], k, what);
    if (want_normals) {
      double out[3] = {0, 0, 0};
      if (!normals.empty()) {
        const double v[3] = {normals[3 * k], normals[3 * k + 1], normals[3 * k + 2]};
        if (std::isfinite(v[0] + v[1] + v[2]) && !xf.singular) {
          for (int r = 0; r < 3; ++r) out[r] = xf.n[r * 3] * v[0] + xf.n[r * 3 + 1] * v[1] + xf.n[r * 3 + 2] * v[2];
          const double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
          if (len > 0 && std::isfinite(len))
            for (double& c : out) c /= len;
          else
            out[0] = out[1] = out[2] = 0;
        } else {
          ++zeroed_normals_;
        }
      }
      for (double c : out) model_.normals.push_back(float(c));
    }
    if (want_colors) {
      for (int c = 0; c < 3; ++c) {
        float value = colors.empty() ? 1.f : colors[size_t(k) * size_t(color_comps) + size_t(c)];
        if (!std::isfinite(value)) fail(what + ": COLOR_0 of vertex " + std::to_string(k) + " is not finite");
        if (value < 0.f || value > 1.f) ++clamped_colors_;
        model_.colors.push_back(std::clamp(value, 0.f, 1.f));
      }
    }
    if (want_radii) {
      const float r = radii[k];
      if (!std::isfinite(r)) fail(what + ": _RADIUS of vertex " + std::to_string(k) + " is not finite");
      // Fuzzing found: a huge node scale turns a finite radius into Inf.
      const float scaled = float(double(r) * xf.radius_scale);
      if (!std::isfinite(scaled))
        fail(what + ": _RADIUS of vertex " + std::to_string(k) + " is not finite after the node transform (it overflows float)");
      model_.radii.push_back(scaled);
    }
  }
  report_.vertices += n;
}

bool isTriangleMode(int mode) {
  return mode == -1 || mode == TINYGLTF_MODE_TRIANGLES || mode == TINYGLTF_MODE_TRIANGLE_STRIP ||
         mode == TINYGLTF_MODE_TRIANGLE_FAN;
}

const char* modeName(int mode) {
  switch (mode) {
    case 0: return "POINTS";
    case 1: return "LINES";
    case 2: return "LINE_LOOP";
    case 3: return "LINE_STRIP";
    case 4: return "TRIANGLES";
    case 5: return "TRIANGLE_STRIP";
    case 6: return "TRIANGLE_FAN";
    default: return "invalid";
  }
}

void Reader::run() {
  if (gltf_.meshes.empty()) fail("no mesh in the file (nothing to read)");
  std::vector<Instance> instances;
  collectInstances(instances);
  if (instances.empty()) fail("no mesh in the scene (no node of the default scene refers to a mesh)");

  // Decide what the model is: triangles win over points when a file has both.
  size_t triangle_prims = 0, point_prims = 0, line_prims = 0;
  bool tri_normals = false, tri_colors = false;
  bool pt_normals = false, pt_colors = false, pt_radii = true;
  int first_line_mode = -1;
  std::string first_line_prim;
  for (const Instance& inst : instances) {
    const tinygltf::Mesh& mesh = gltf_.meshes[size_t(inst.mesh)];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = mesh.primitives[p];
      auto has = [&](const char* a) { return prim.attributes.count(a) != 0; };
      if (isTriangleMode(prim.mode)) {
        ++triangle_prims;
        tri_normals |= has("NORMAL");
        tri_colors |= has("COLOR_0");
      } else if (prim.mode == TINYGLTF_MODE_POINTS) {
        ++point_prims;
        pt_normals |= has("NORMAL");
        pt_colors |= has("COLOR_0");
        pt_radii &= has("_RADIUS");
      } else if (prim.mode >= 1 && prim.mode <= 3) {
        if (line_prims++ == 0) {
          first_line_mode = prim.mode;
          first_line_prim = primName(inst.mesh, int(p));
        }
      } else {
        fail(primName(inst.mesh, int(p)) + ": primitive mode " + std::to_string(prim.mode) + " is not a glTF mode");
      }
    }
  }
  if (triangle_prims == 0 && point_prims == 0) {
    if (line_prims > 0)
      fail(first_line_prim + ": mode " + std::to_string(first_line_mode) + " (" + modeName(first_line_mode) +
           ") is not supported (only TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN and POINTS)");
    fail("the meshes have no primitives");
  }
  if (line_prims > 0)
    report_.warnings.push_back("skipped " + std::to_string(line_prims) + " line primitive(s) (LINES, LINE_LOOP, LINE_STRIP)");

  if (triangle_prims > 0) {
    if (point_prims > 0)
      report_.warnings.push_back("the file mixes triangles and points: read the " + std::to_string(triangle_prims) +
                                 " triangle primitive(s), skipped the " + std::to_string(point_prims) + " POINTS primitive(s)");
    // UVs are kept only when some primitive ends up textured; decided per primitive in the pass.
    bool any_textured = false;
    for (const Instance& inst : instances)
      for (const tinygltf::Primitive& prim : gltf_.meshes[size_t(inst.mesh)].primitives)
        if (isTriangleMode(prim.mode) && materialInfo(prim.material).textured &&
            prim.attributes.count("TEXCOORD_" + std::to_string(materialInfo(prim.material).texcoord)))
          any_textured = true;
    for (const Instance& inst : instances) {
      const tinygltf::Mesh& mesh = gltf_.meshes[size_t(inst.mesh)];
      for (size_t p = 0; p < mesh.primitives.size(); ++p)
        if (isTriangleMode(mesh.primitives[p].mode)) readTriangles(inst, int(p), tri_normals, tri_colors, any_textured);
    }
    if (model_.triangles.empty()) fail("no triangle left (all are degenerate)");
    // One material for everything: store it without per-triangle indices.
    if (model_.materials.size() == 1) model_.triangle_materials.clear();
    report_.attributes.push_back("position");
    if (tri_normals) report_.attributes.push_back("normal");
    if (tri_colors) report_.attributes.push_back("color");
    if (any_textured) {
      report_.attributes.push_back("uv");
      report_.attributes.push_back("texture");
    }
  } else {
    bool any_radius = false;
    for (const Instance& inst : instances)
      for (const tinygltf::Primitive& prim : gltf_.meshes[size_t(inst.mesh)].primitives)
        if (prim.mode == TINYGLTF_MODE_POINTS && prim.attributes.count("_RADIUS")) any_radius = true;
    if (any_radius && !pt_radii)
      report_.warnings.push_back("only some POINTS primitives have _RADIUS: radii ignored (estimated instead)");
    for (const Instance& inst : instances) {
      const tinygltf::Mesh& mesh = gltf_.meshes[size_t(inst.mesh)];
      for (size_t p = 0; p < mesh.primitives.size(); ++p)
        if (mesh.primitives[p].mode == TINYGLTF_MODE_POINTS) readPoints(inst, int(p), pt_normals, pt_colors, pt_radii);
    }
    if (model_.positions.empty()) fail("the POINTS primitives hold no point");
    if (pt_radii) {
      size_t bad = 0;
      for (float r : model_.radii) bad += r > 0.f ? 0 : 1;
      if (bad > 0) {
        report_.warnings.push_back(std::to_string(bad) + " point(s) have a _RADIUS <= 0: radii ignored (estimated instead)");
        model_.radii.clear();
        pt_radii = false;
      }
    }
    // Point sets have no per-point material: keep the base color factor when every POINTS
    // primitive shares one material (textures cannot apply without triangles).
    int shared = -2;
    for (const Instance& inst : instances)
      for (const tinygltf::Primitive& prim : gltf_.meshes[size_t(inst.mesh)].primitives)
        if (prim.mode == TINYGLTF_MODE_POINTS) shared = (shared == -2 || shared == prim.material) ? prim.material : -3;
    if (shared >= 0) {
      Material m = materialInfo(shared).material;
      m.base_color_image = -1;
      model_.materials.push_back(m);
    } else if (shared == -3) {
      report_.warnings.push_back("POINTS primitives use different materials: material colors ignored");
    }
    report_.attributes.push_back("position");
    if (pt_normals) report_.attributes.push_back("normal");
    if (pt_colors) report_.attributes.push_back("color");
    if (pt_radii) report_.attributes.push_back("radius");
  }
  report_.triangles = model_.triangleCount();
  if (dropped_degenerate_ > 0)
    report_.warnings.push_back("dropped " + std::to_string(dropped_degenerate_) + " degenerate triangle(s) (a repeated vertex)");
  if (zeroed_normals_ > 0)
    report_.warnings.push_back(std::to_string(zeroed_normals_) + " normal(s) were not finite or the node transform is singular: set to zero (re-estimated)");
  if (clamped_colors_ > 0)
    report_.warnings.push_back(std::to_string(clamped_colors_) + " COLOR_0 component(s) outside [0, 1] clamped");
}

std::string baseDirOf(const std::string& name) {
  const size_t slash = name.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return name.substr(0, slash);
}

// tinygltf quotes a buffer's whole data URI when it cannot decode it ("Failed to decode 'uri' :
// data:...;base64,<megabytes> in Buffer"); fuzzing showed such one-line errors megabytes long.
// Keeps the media type and the length only.
std::string shortenDataUris(std::string line) {
  size_t at = 0;
  while ((at = line.find("data:", at)) != std::string::npos) {
    size_t end = line.find_first_of(" '\"", at);
    if (end == std::string::npos) end = line.size();
    const size_t comma = line.find(',', at);
    if (comma != std::string::npos && comma < end && end - comma > 33) {
      const std::string summary = "...(" + std::to_string(end - comma - 1) + " characters)";
      line.replace(comma + 1, end - comma - 1, summary);
      end = comma + 1 + summary.size();
    }
    at = end;
  }
  return line;
}

// Rewords tinygltf's first error line when it is about a file fas looked for.
std::string translateTinygltfError(const std::string& err, const FileAccess& access) {
  const std::string line = firstLine(err);
  const std::string not_found = "File not found : ";
  if (line.rfind(not_found, 0) == 0) {
    const std::string uri = line.substr(not_found.size());
    const std::string shown = uri.size() > 80 ? uri.substr(0, 77) + "..." : uri;
    for (const std::string& refused : access.refused)
      if (refused == uri) return "external file '" + shown + "' lies outside the glTF's folder (refused)";
    return "buffer file '" + shown + "' not found beside the glTF";
  }
  if (line.empty()) return "glTF parse error";
  return "glTF parse error: " + shortenDataUris(line);
}

}  // namespace

bool readGltfFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                        ReadReport& report, std::string& error) {
  model = InputModel{};
  report = ReadReport{};
  report.file_bytes = size;
  try {
    const bool is_glb = size >= 4 && readU32(data) == kGlbMagic;
    report.format = is_glb ? "glb" : "gltf";
    GlbView glb;
    const uint8_t* json_text = data;
    size_t json_size = size;
    if (is_glb) {
      glb = parseGlb(data, size, report);
      json_text = glb.json;
      json_size = glb.json_size;
    } else {
      size_t k = 0;
      if (size >= 3 && data[0] == 0xEF && data[1] == 0xBB && data[2] == 0xBF) k = 3;  // UTF-8 BOM
      while (k < size && (data[k] == ' ' || data[k] == '\t' || data[k] == '\r' || data[k] == '\n')) ++k;
      if (k == size) fail("not a glTF file (empty)");
      if (data[k] != '{') fail("not a glTF file (neither the GLB magic nor a JSON object)");
    }
    if (size > size_t(std::numeric_limits<uint32_t>::max())) fail("larger than 4 GiB, which glTF does not allow");
    precheckJson(parseJson(json_text, json_size), is_glb ? &glb : nullptr);

    FileAccess access;
    const std::string base_dir = baseDirOf(name);
    access.prefix = base_dir.back() == '/' ? base_dir : base_dir + "/";
    ImageBytes image_bytes;
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({&fsFileExists, &fsExpandFilePath, &fsReadWholeFile, &fsWriteWholeFile, &access});
    loader.SetImageLoader(&keepImageBytes, &image_bytes);
    tinygltf::Model gltf;
    std::string err, warn;
    const bool loaded = is_glb ? loader.LoadBinaryFromMemory(&gltf, &err, &warn, data, unsigned(glb.length), base_dir)
                               : loader.LoadASCIIFromString(&gltf, &err, &warn, reinterpret_cast<const char*>(data),
                                                            unsigned(size), base_dir);
    if (!loaded) fail(translateTinygltfError(err, access));
    size_t begin = 0;
    while (begin < warn.size()) {
      size_t end = warn.find('\n', begin);
      if (end == std::string::npos) end = warn.size();
      std::string line = firstLine(warn.substr(begin, end - begin));
      if (!line.empty()) report.warnings.push_back("tinygltf: " + line);
      begin = end + 1;
    }
    Reader(gltf, image_bytes, model, report).run();
  } catch (const Failure& f) {
    error = name + ": " + f.what();
    model = InputModel{};
    return false;
  } catch (const std::bad_alloc&) {
    error = name + ": out of memory while reading";
    model = InputModel{};
    return false;
  } catch (const std::exception& e) {
    error = name + ": glTF parse error: " + firstLine(e.what());
    model = InputModel{};
    return false;
  } catch (...) {
    error = name + ": glTF parse error";
    model = InputModel{};
    return false;
  }
  return true;
}

bool readGltf(const std::string& path, InputModel& model, ReadReport& report, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!readModelFileBytes(path, bytes, error)) {
    model = InputModel{};
    report = ReadReport{};
    return false;
  }
  return readGltfFromMemory(bytes.data(), bytes.size(), path, model, report, error);
}

}  // namespace fas

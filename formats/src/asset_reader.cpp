// Reader of baked glTF/GLB assets (docs/format.md). Everything read from the file is checked
// before use: every index against its array, every byte range against its buffer, every
// meshopt stream against its declared size, and the hierarchy with rt::validateHierarchy.
// nlohmann::json is used without exceptions for parsing; the accessors below check types
// first, and a catch-all converts anything unexpected into a message, so no exception leaves.
#include "fas/formats/asset_reader.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "fas/formats/io.h"

namespace fas {

rt::HierarchyView ReadAsset::view() const {
  rt::HierarchyView v;
  v.version = rt::kHierarchyVersion;
  v.node_count = uint32_t(asset.parent.size());
  v.leaf_count = asset.leaf_count;
  v.root_count = asset.root_count;
  v.parent = asset.parent.data();
  v.first_child = asset.first_child.data();
  v.child_count = asset.child_count.data();
  v.step = asset.step.data();
  v.error = asset.error.data();
  v.bounds = asset.bounds.data();
  v.level_count = uint32_t(level_error.size());
  v.level_error = level_error.data();
  v.level_size = level_size.data();
  return v;
}

namespace {

using Json = nlohmann::json;

constexpr int kFloat = 5126, kUnsignedInt = 5125, kShort = 5122, kByte = 5120, kUnsignedShort = 5123,
              kUnsignedByte = 5121;
// Refuses to allocate more than this for decoded data, whatever a hostile file declares.
constexpr uint64_t kMaxDecodedBytes = uint64_t(4) << 30;

struct Span {
  const uint8_t* data = nullptr;
  uint64_t size = 0;
};

class Reader {
 public:
  Reader(const std::string& name, const std::string& base_dir) : name_(name), base_dir_(base_dir) {}

  bool read(const uint8_t* data, size_t size, ReadAsset& out);
  const std::string& error() const { return error_; }

 private:
  bool fail(const std::string& problem) {
    if (error_.empty()) error_ = name_ + ": " + problem;
    return false;
  }

  // Typed field access: false (with a message) when present with the wrong type, or missing
  // while required.
  bool getUint(const Json& obj, const char* key, uint64_t& out, bool required, uint64_t fallback = 0) {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) return fail(std::string("missing \"") + key + "\"");
      out = fallback;
      return true;
    }
    if (!it->is_number_unsigned()) {
      if (it->is_number_integer() || it->is_number_float())
        return fail(std::string("\"") + key + "\" must be a non-negative integer");
      return fail(std::string("\"") + key + "\" must be an integer");
    }
    out = it->get<uint64_t>();
    return true;
  }
  bool getNumber(const Json& obj, const char* key, double& out) {
    auto it = obj.find(key);
    if (it == obj.end()) return fail(std::string("missing \"") + key + "\"");
    if (!it->is_number()) return fail(std::string("\"") + key + "\" must be a number");
    out = it->get<double>();
    if (!std::isfinite(out)) return fail(std::string("\"") + key + "\" is not finite");
    return true;
  }
  const Json* getObject(const Json& obj, const char* key, bool required) {
    auto it = obj.find(key);
    if (it == obj.end() || !it->is_object()) {
      if (required || it != obj.end()) fail(std::string("\"") + key + "\" must be an object");
      return nullptr;
    }
    return &*it;
  }
  const Json* getArray(const Json& obj, const char* key, bool required) {
    auto it = obj.find(key);
    if (it == obj.end() || !it->is_array()) {
      if (required || it != obj.end()) fail(std::string("\"") + key + "\" must be an array");
      return nullptr;
    }
    return &*it;
  }

  bool loadBuffers();
  bool loadView(uint64_t index, Span& out, uint64_t& stride);
  // An accessor's fields that readFloats and readUints both check; `type` is null when absent
  // or not a string. `where` names the accessor in messages.
  struct Accessor {
    const Json* json = nullptr;
    const Json* type = nullptr;
    uint64_t view = 0, offset = 0, count = 0, ctype = 0;
    std::string where;
  };
  bool readAccessor(uint64_t index, const char* what, Accessor& out);
  // The accessor's bufferView, checked to hold `count` elements of `elem` bytes at `offset`
  // (aligned to `align`) with its stride (0: tightly packed).
  bool accessorElements(const Accessor& a, uint64_t elem, uint64_t align, Span& span, uint64_t& stride);
  // Reads accessor `index` as `comps` floats per element (normalized integers mapped to [-1, 1]
  // or [0, 1], non-normalized SHORT positions as integers for dequantization).
  bool readFloats(uint64_t index, uint32_t comps, uint64_t expected_count, std::vector<float>& out,
                  bool allow_quantized, bool* quantized, const char* what);
  bool readUints(uint64_t index, uint64_t expected_count, std::vector<uint32_t>& out, const char* what);
  bool readPoints(const Json& attributes, uint64_t count, SurfelCloud& out, bool allow_quantized,
                  bool& quantized, const char* what);

  std::string name_, base_dir_;
  std::string error_;
  Json doc_;
  Span glb_bin_;
  bool is_glb_ = false;
  std::vector<std::vector<uint8_t>> external_;  // owned bytes of .bin files
  std::vector<Span> buffers_;                    // data per buffer (size 0 data null for fallback)
  std::vector<uint64_t> buffer_lengths_;
  std::vector<bool> view_loaded_;
  std::vector<Span> views_;
  std::vector<uint64_t> view_strides_;
  std::vector<std::vector<uint8_t>> decoded_;   // decoded meshopt views
  uint64_t decoded_total_ = 0;
  bool compressed_ = false;
};

// %XX escapes of a relative URI reference; false for a malformed escape.
bool percentDecode(const std::string& in, std::string& out) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  out.clear();
  for (size_t i = 0; i < in.size(); ++i) {
    if (in[i] != '%') {
      out.push_back(in[i]);
      continue;
    }
    if (i + 2 >= in.size()) return false;
    const int hi = hex(in[i + 1]), lo = hex(in[i + 2]);
    if (hi < 0 || lo < 0) return false;
    out.push_back(char(hi * 16 + lo));
    i += 2;
  }
  return true;
}

uint32_t readU32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

bool Reader::loadBuffers() {
  const Json* buffers = getArray(doc_, "buffers", true);
  if (!buffers) return false;
  buffers_.resize(buffers->size());
  buffer_lengths_.resize(buffers->size());
  for (size_t i = 0; i < buffers->size(); ++i) {
    const Json& b = (*buffers)[i];
    if (!b.is_object()) return fail("buffer " + std::to_string(i) + " is not an object");
    uint64_t length = 0;
    if (!getUint(b, "byteLength", length, true)) return false;
    buffer_lengths_[i] = length;
    auto uri = b.find("uri");
    if (uri == b.end()) {
      bool fallback = false;
      if (const Json* ext = getObject(b, "extensions", false))
        if (const Json* m = getObject(*ext, "EXT_meshopt_compression", false)) {
          auto f = m->find("fallback");
          fallback = f != m->end() && f->is_boolean() && f->get<bool>();
        }
      if (!error_.empty()) return false;
      if (fallback) continue;  // no data: every view on it must be meshopt-compressed
      if (i != 0 || !is_glb_) return fail("buffer " + std::to_string(i) + " has no data (no uri)");
      if (glb_bin_.size < length) return fail("GLB BIN chunk is shorter than buffer 0's byteLength");
      buffers_[i] = {glb_bin_.data, length};
      continue;
    }
    if (!uri->is_string()) return fail("buffer " + std::to_string(i) + " uri is not a string");
    const std::string raw = uri->get<std::string>();
    std::string u;
    if (!percentDecode(raw, u) || u.empty() || raw.rfind("data:", 0) == 0 || u.find('/') != std::string::npos ||
        u.find('\\') != std::string::npos || u.find(':') != std::string::npos || u == "." || u == ".." ||
        u.find('\0') != std::string::npos)
      return fail("buffer uri \"" + raw + "\" is not a plain file name beside the asset");
    external_.emplace_back();
    std::string file_error;
    const std::string path = base_dir_.empty() ? u : base_dir_ + "/" + u;
    if (!readFileBytes(path, external_.back(), file_error)) return fail("buffer " + std::to_string(i) + ": " + file_error);
    if (external_.back().size() < length) return fail(u + " is shorter than its byteLength (truncated)");
    buffers_[i] = {external_.back().data(), length};
  }
  return true;
}

bool Reader::loadView(uint64_t index, Span& out, uint64_t& stride) {
  const Json* views = getArray(doc_, "bufferViews", true);
  if (!views) return false;
  if (index >= views->size()) return fail("bufferView index " + std::to_string(index) + " out of range");
  if (view_loaded_.size() != views->size()) {
    view_loaded_.assign(views->size(), false);
    views_.assign(views->size(), Span{});
    view_strides_.assign(views->size(), 0);
    decoded_.assign(views->size(), {});
  }
  if (view_loaded_[index]) {
    out = views_[index];
    stride = view_strides_[index];
    return true;
  }
  const Json& v = (*views)[index];
  const std::string where = "bufferView " + std::to_string(index);
  if (!v.is_object()) return fail(where + " is not an object");
  uint64_t buffer = 0, offset = 0, length = 0;
  if (!getUint(v, "buffer", buffer, true) || !getUint(v, "byteOffset", offset, false) ||
      !getUint(v, "byteLength", length, true) || !getUint(v, "byteStride", stride, false))
    return false;
  if (buffer >= buffers_.size()) return fail(where + ": buffer index out of range");
  if (offset > buffer_lengths_[buffer] || length > buffer_lengths_[buffer] - offset)
    return fail(where + " lies outside its buffer");
  const Json* ext = nullptr;
  if (const Json* exts = getObject(v, "extensions", false)) ext = getObject(*exts, "EXT_meshopt_compression", false);
  if (!error_.empty()) return false;
  if (!ext) {
    if (!buffers_[buffer].data) return fail(where + " refers to a buffer with no data");
    out = {buffers_[buffer].data + offset, length};
  } else {
    uint64_t src = 0, src_offset = 0, src_length = 0, src_stride = 0, count = 0;
    if (!getUint(*ext, "buffer", src, true) || !getUint(*ext, "byteOffset", src_offset, false) ||
        !getUint(*ext, "byteLength", src_length, true) || !getUint(*ext, "byteStride", src_stride, true) ||
        !getUint(*ext, "count", count, true))
      return false;
    auto mode = ext->find("mode");
    if (mode == ext->end() || !mode->is_string() || mode->get<std::string>() != "ATTRIBUTES")
      return fail(where + ": only EXT_meshopt_compression mode ATTRIBUTES is supported");
    if (src >= buffers_.size() || !buffers_[src].data) return fail(where + ": compressed buffer has no data");
    if (src_offset > buffer_lengths_[src] || src_length > buffer_lengths_[src] - src_offset)
      return fail(where + ": compressed data lies outside its buffer");
    // meshopt's decoder asserts on these, so they are checked first.
    if (src_stride == 0 || src_stride > 256 || src_stride % 4 != 0)
      return fail(where + ": meshopt byteStride must be a multiple of 4 up to 256");
    if (count > length / src_stride || count * src_stride != length)
      return fail(where + ": meshopt count * byteStride does not match byteLength");
    if (length > kMaxDecodedBytes - decoded_total_ || length / 512 > src_length + 1024)
      return fail(where + ": decoded size is implausibly large for its compressed size");
    decoded_total_ += length;
    std::vector<uint8_t>& dst = decoded_[index];
    dst.assign(length, 0);
    if (count && meshopt_decodeVertexBuffer(dst.data(), count, src_stride, buffers_[src].data + src_offset,
                                            src_length) != 0)
      return fail(where + ": corrupt meshopt vertex stream");
    auto filter = ext->find("filter");
    if (filter != ext->end()) {
      if (!filter->is_string()) return fail(where + ": meshopt filter must be a string");
      const std::string f = filter->get<std::string>();
      if (f == "OCTAHEDRAL") {
        if (src_stride != 4 && src_stride != 8) return fail(where + ": OCTAHEDRAL filter needs byteStride 4 or 8");
        if (count) meshopt_decodeFilterOct(dst.data(), count, src_stride);
      } else if (f == "QUATERNION") {
        if (src_stride != 8) return fail(where + ": QUATERNION filter needs byteStride 8");
        if (count) meshopt_decodeFilterQuat(dst.data(), count, src_stride);
      } else if (f == "EXPONENTIAL") {
        if (count) meshopt_decodeFilterExp(dst.data(), count, src_stride);
      } else if (f != "NONE") {
        return fail(where + ": unknown meshopt filter \"" + f + "\"");
      }
    }
    if (stride != 0 && stride != src_stride) return fail(where + ": byteStride differs from the meshopt byteStride");
    stride = src_stride;
    out = {dst.data(), length};
    compressed_ = true;
  }
  views_[index] = out;
  view_strides_[index] = stride;
  view_loaded_[index] = true;
  return true;
}

uint32_t componentBytes(int type) {
  switch (type) {
    case kByte: case kUnsignedByte: return 1;
    case kShort: case kUnsignedShort: return 2;
    case kUnsignedInt: case kFloat: return 4;
  }
  return 0;
}

uint32_t typeComponents(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  return 0;
}

bool Reader::readAccessor(uint64_t index, const char* what, Accessor& out) {
  const Json* accessors = getArray(doc_, "accessors", true);
  if (!accessors) return false;
  out.where = std::string(what) + " (accessor " + std::to_string(index) + ")";
  if (index >= accessors->size()) return fail(out.where + ": accessor index out of range");
  const Json& a = (*accessors)[index];
  if (!a.is_object()) return fail(out.where + " is not an object");
  if (a.contains("sparse")) return fail(out.where + ": sparse accessors are not supported");
  if (!getUint(a, "bufferView", out.view, true) || !getUint(a, "byteOffset", out.offset, false) ||
      !getUint(a, "count", out.count, true) || !getUint(a, "componentType", out.ctype, true))
    return false;
  out.json = &a;
  auto type = a.find("type");
  out.type = type != a.end() && type->is_string() ? &*type : nullptr;
  return true;
}

bool Reader::accessorElements(const Accessor& a, uint64_t elem, uint64_t align, Span& span, uint64_t& stride) {
  if (!loadView(a.view, span, stride)) return false;
  if (stride == 0) stride = elem;
  if (stride < elem) return fail(a.where + ": byteStride smaller than the element");
  if (a.offset % align != 0) return fail(a.where + ": misaligned byteOffset");
  if (a.count > 0 &&
      (a.offset > span.size || span.size - a.offset < elem || (span.size - a.offset - elem) / stride < a.count - 1))
    return fail(a.where + " lies outside its bufferView (truncated?)");
  return true;
}

bool Reader::readFloats(uint64_t index, uint32_t comps, uint64_t expected_count, std::vector<float>& out,
                        bool allow_quantized, bool* quantized, const char* what) {
  Accessor acc;
  if (!readAccessor(index, what, acc)) return false;
  const std::string& where = acc.where;
  const Json& a = *acc.json;
  const uint64_t offset = acc.offset, count = acc.count, ctype = acc.ctype;
  if (!acc.type) return fail(where + ": missing type");
  if (typeComponents(acc.type->get<std::string>()) != comps)
    return fail(where + ": unexpected type " + acc.type->get<std::string>());
  bool normalized = false;
  if (auto n = a.find("normalized"); n != a.end()) {
    if (!n->is_boolean()) return fail(where + ": normalized must be a boolean");
    normalized = n->get<bool>();
  }
  if (count != expected_count)
    return fail(where + ": count " + std::to_string(count) + ", expected " + std::to_string(expected_count));
  const uint32_t cbytes = componentBytes(int(ctype));
  if (!cbytes) return fail(where + ": unknown componentType");
  const bool is_float = ctype == kFloat;
  if (!is_float) {
    if (ctype == kUnsignedInt) return fail(where + ": UNSIGNED_INT is not a float attribute");
    if (!normalized && !(allow_quantized && ctype == kShort)) return fail(where + ": integer data must be normalized");
    if (!normalized && quantized) *quantized = true;
    if (normalized && allow_quantized && quantized) *quantized = true;
  }
  Span span;
  uint64_t stride = 0;
  if (!accessorElements(acc, uint64_t(cbytes) * comps, cbytes, span, stride)) return false;
  out.resize(count * comps);
  for (uint64_t i = 0; i < count; ++i) {
    const uint8_t* p = span.data + offset + i * stride;
    for (uint32_t c = 0; c < comps; ++c) {
      const uint8_t* q = p + c * cbytes;
      float v = 0.f;
      switch (ctype) {
        case kFloat: std::memcpy(&v, q, 4); break;
        case kByte: { int8_t x; std::memcpy(&x, q, 1); v = std::max(float(x) / 127.f, -1.f); break; }
        case kUnsignedByte: v = float(*q) / 255.f; break;
        case kShort: {
          int16_t x;
          std::memcpy(&x, q, 2);
          v = normalized ? std::max(float(x) / 32767.f, -1.f) : float(x);
          break;
        }
        case kUnsignedShort: { uint16_t x; std::memcpy(&x, q, 2); v = float(x) / 65535.f; break; }
      }
      out[i * comps + c] = v;
    }
  }
  return true;
}

bool Reader::readUints(uint64_t index, uint64_t expected_count, std::vector<uint32_t>& out, const char* what) {
  Accessor acc;
  if (!readAccessor(index, what, acc)) return false;
  const std::string& where = acc.where;
  if (!acc.type || acc.type->get<std::string>() != "SCALAR") return fail(where + ": expected type SCALAR");
  if (acc.ctype != kUnsignedInt) return fail(where + ": expected componentType UNSIGNED_INT");
  if (acc.count != expected_count)
    return fail(where + ": count " + std::to_string(acc.count) + ", expected " + std::to_string(expected_count));
  Span span;
  uint64_t stride = 0;
  if (!accessorElements(acc, 4, 4, span, stride)) return false;
  out.resize(acc.count);
  for (uint64_t i = 0; i < acc.count; ++i) out[i] = readU32(span.data + acc.offset + i * stride);
  return true;
}

bool Reader::readPoints(const Json& attributes, uint64_t count, SurfelCloud& out, bool allow_quantized,
                        bool& quantized, const char* what) {
  uint64_t pos = 0, nrm = 0, col = 0, rad = 0;
  if (!getUint(attributes, "POSITION", pos, true) || !getUint(attributes, "NORMAL", nrm, true) ||
      !getUint(attributes, "COLOR_0", col, true) || !getUint(attributes, "_RADIUS", rad, true))
    return false;
  const std::string w = what;
  bool qpos = false, qother = false;
  if (!readFloats(pos, 3, count, out.positions, allow_quantized, &qpos, (w + " POSITION").c_str()) ||
      !readFloats(nrm, 3, count, out.normals, allow_quantized, &qother, (w + " NORMAL").c_str()) ||
      !readFloats(col, 3, count, out.colors, allow_quantized, &qother, (w + " COLOR_0").c_str()) ||
      !readFloats(rad, 1, count, out.radii, false, nullptr, (w + " _RADIUS").c_str()))
    return false;
  quantized = qpos || qother;
  for (float v : out.normals)
    if (!std::isfinite(v)) return fail(w + ": non-finite normal");
  for (float v : out.colors)
    if (!std::isfinite(v)) return fail(w + ": non-finite color");
  for (float v : out.radii)
    if (!std::isfinite(v) || v < 0.f) return fail(w + ": non-finite or negative radius");
  return true;
}

bool Reader::read(const uint8_t* data, size_t size, ReadAsset& out) {
  out = ReadAsset{};
  const uint8_t* json_begin = data;
  size_t json_size = size;
  if (size >= 4 && readU32(data) == 0x46546C67u) {
    is_glb_ = true;
    if (size < 20) return fail("truncated GLB header");
    if (readU32(data + 4) != 2) return fail("unsupported GLB container version " + std::to_string(readU32(data + 4)));
    const uint64_t total = readU32(data + 8);
    if (total > size) return fail("GLB length " + std::to_string(total) + " exceeds the file size (truncated)");
    if (total < 20) return fail("GLB length " + std::to_string(total) + " is smaller than its headers");
    const uint64_t json_len = readU32(data + 12);
    if (readU32(data + 16) != 0x4E4F534Au) return fail("first GLB chunk is not JSON");
    if (json_len > total - 20) return fail("GLB JSON chunk exceeds the file (truncated)");
    json_begin = data + 20;
    json_size = json_len;
    uint64_t at = 20 + json_len;
    if (total - at >= 8) {
      const uint64_t bin_len = readU32(data + at);
      if (readU32(data + at + 4) == 0x004E4942u) {
        if (bin_len > total - at - 8) return fail("GLB BIN chunk exceeds the file (truncated)");
        glb_bin_ = {data + at + 8, bin_len};
      }
    }
  }
  doc_ = Json::parse(json_begin, json_begin + json_size, nullptr, false);
  if (doc_.is_discarded() || !doc_.is_object()) return fail("not a glTF file (JSON does not parse)");

  const Json* asset_info = getObject(doc_, "asset", true);
  if (!asset_info) return false;
  auto version = asset_info->find("version");
  if (version == asset_info->end() || !version->is_string() || version->get<std::string>().rfind("2.", 0) != 0)
    return fail("not a glTF 2.x file");
  if (auto g = asset_info->find("generator"); g != asset_info->end() && g->is_string()) out.generator = g->get<std::string>();
  if (const Json* required = getArray(doc_, "extensionsRequired", false)) {
    for (const Json& e : *required) {
      const std::string n = e.is_string() ? e.get<std::string>() : std::string("?");
      if (n != "EXT_meshopt_compression" && n != "KHR_mesh_quantization")
        return fail("required extension " + printableText(n) + " is not supported");
    }
  }
  if (!error_.empty()) return false;

  const Json* exts = getObject(doc_, "extensions", false);
  const Json* h = exts ? getObject(*exts, "FAS_surfel_hierarchy", false) : nullptr;
  if (!error_.empty()) return false;
  if (!h) return fail("no FAS_surfel_hierarchy extension: not a baked fas asset");
  uint64_t hversion = 0;
  if (auto v = h->find("version"); v == h->end() || !v->is_number_unsigned()) {
    return fail("FAS_surfel_hierarchy has no valid version");
  } else {
    hversion = v->get<uint64_t>();
  }
  if (hversion != rt::kHierarchyVersion)
    return fail("FAS_surfel_hierarchy version " + std::to_string(hversion) + " is not supported (this reader reads version " +
                std::to_string(rt::kHierarchyVersion) + "); re-bake the model with a matching fas-bake");

  if (!loadBuffers()) return false;

  uint64_t node_count = 0, leaf_count = 0, root_count = 0;
  if (!getUint(*h, "nodeCount", node_count, true) || !getUint(*h, "leafCount", leaf_count, true) ||
      !getUint(*h, "rootCount", root_count, true))
    return false;
  if (node_count == 0 || node_count >= rt::kNoNode || leaf_count > node_count || root_count > node_count)
    return fail("FAS_surfel_hierarchy: inconsistent counts");
  BakedAsset& a = out.asset;
  a.generator = out.generator;
  a.leaf_count = uint32_t(leaf_count);
  a.root_count = uint32_t(root_count);
  const Json* attributes = getObject(*h, "attributes", true);
  if (!attributes) return false;
  bool pool_quantized = false;
  if (!readPoints(*attributes, node_count, a.pool, false, pool_quantized, "FAS_surfel_hierarchy node pool")) return false;
  for (float v : a.pool.positions)
    if (!std::isfinite(v)) return fail("FAS_surfel_hierarchy node pool: non-finite position");
  uint64_t acc = 0;
  if (!getUint(*h, "parent", acc, true) || !readUints(acc, node_count, a.parent, "FAS_surfel_hierarchy parent") ||
      !getUint(*h, "firstChild", acc, true) ||
      !readUints(acc, node_count, a.first_child, "FAS_surfel_hierarchy firstChild") ||
      !getUint(*h, "childCount", acc, true) ||
      !readUints(acc, node_count, a.child_count, "FAS_surfel_hierarchy childCount") ||
      !getUint(*h, "step", acc, true) || !readUints(acc, node_count, a.step, "FAS_surfel_hierarchy step") ||
      !getUint(*h, "error", acc, true) ||
      !readFloats(acc, 1, node_count, a.error, false, nullptr, "FAS_surfel_hierarchy error") ||
      !getUint(*h, "bounds", acc, true) ||
      !readFloats(acc, 4, node_count, a.bounds, false, nullptr, "FAS_surfel_hierarchy bounds"))
    return false;

  const Json* levels = getArray(*h, "levels", true);
  if (!levels) return false;
  if (levels->empty() || levels->size() > 1024) return fail("FAS_surfel_hierarchy: bad level count");
  const Json* nodes = getArray(doc_, "nodes", true);
  const Json* meshes = getArray(doc_, "meshes", true);
  if (!nodes || !meshes) return false;
  a.levels.resize(levels->size());
  out.level_points.resize(levels->size());
  for (size_t l = 0; l < levels->size(); ++l) {
    const Json& lj = (*levels)[l];
    const std::string where = "level " + std::to_string(l);
    if (!lj.is_object()) return fail(where + " is not an object");
    BakedLevel& level = a.levels[l];
    uint64_t node = 0, count = 0;
    double ratio = 0, gerr = 0, coverage = 0;
    if (!getUint(lj, "node", node, true) || !getUint(lj, "count", count, true) || !getNumber(lj, "ratio", ratio) ||
        !getNumber(lj, "geometricError", gerr) || !getNumber(lj, "screenCoverage", coverage) ||
        !getUint(lj, "nodes", acc, true))
      return false;
    if (count == 0 || count > leaf_count) return fail(where + ": count out of range");
    level.ratio = ratio;
    level.geometric_error = float(gerr);
    level.screen_coverage = float(coverage);
    if (!readUints(acc, count, level.nodes, (where + " nodes").c_str())) return false;
    for (uint32_t n : level.nodes)
      if (n >= node_count) return fail(where + ": node index out of range");

    if (node >= nodes->size() || !(*nodes)[node].is_object()) return fail(where + ": node index out of range");
    const Json& nj = (*nodes)[node];
    if (nj.contains("matrix") || nj.contains("rotation")) return fail(where + ": LOD node has an unsupported matrix/rotation");
    double t[3] = {0, 0, 0}, s[3] = {1, 1, 1};
    for (int k = 0; k < 2; ++k) {
      auto it = nj.find(k == 0 ? "translation" : "scale");
      if (it == nj.end()) continue;
      if (!it->is_array() || it->size() != 3) return fail(where + ": bad node transform");
      for (int c = 0; c < 3; ++c) {
        if (!(*it)[c].is_number()) return fail(where + ": bad node transform");
        (k == 0 ? t : s)[c] = (*it)[c].get<double>();
      }
    }
    uint64_t mesh = 0;
    if (!getUint(nj, "mesh", mesh, true)) return false;
    if (mesh >= meshes->size() || !(*meshes)[mesh].is_object()) return fail(where + ": mesh index out of range");
    const Json* prims = getArray((*meshes)[mesh], "primitives", true);
    if (!prims) return false;
    if (prims->size() != 1 || !(*prims)[0].is_object()) return fail(where + ": mesh must have one primitive");
    uint64_t mode = 4;
    if (!getUint((*prims)[0], "mode", mode, false, 4)) return false;
    if (mode != 0) return fail(where + ": primitive is not POINTS");
    const Json* pattr = getObject((*prims)[0], "attributes", true);
    if (!pattr) return false;
    SurfelCloud& pts = out.level_points[l];
    bool quantized = false;
    if (!readPoints(*pattr, count, pts, true, quantized, where.c_str())) return false;
    out.quantized = out.quantized || quantized;
    for (size_t i = 0; i < pts.positions.size(); ++i) {
      const double v = t[i % 3] + s[i % 3] * double(pts.positions[i]);
      if (!std::isfinite(v)) return fail(where + ": non-finite position");
      pts.positions[i] = float(v);
    }
    pts.has_color = true;
    out.level_error.push_back(level.geometric_error);
    out.level_size.push_back(uint32_t(count));
  }
  out.compressed = compressed_;

  const rt::HierarchyView v = out.view();
  std::vector<uint8_t> scratch(rt::validateScratchBound(v.node_count));
  const rt::Status st = rt::validateHierarchy(v, scratch.data(), scratch.size());
  if (st != rt::Status::Ok) return fail(std::string("FAS_surfel_hierarchy: ") + rt::statusString(st));
  return true;
}

std::string directoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

}  // namespace

bool readAssetFromMemory(const uint8_t* data, size_t size, const std::string& name, const std::string& base_dir,
                         ReadAsset& out, std::string& error) {
  Reader reader(name, base_dir);
  bool ok = false;
  try {
    ok = reader.read(data, size, out);
    if (!ok) error = reader.error();
  } catch (const std::exception& e) {
    error = name + ": " + e.what();
    ok = false;
  }
  if (!ok) out = ReadAsset{};
  return ok;
}

bool readAsset(const std::string& path, ReadAsset& out, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  return readAssetFromMemory(bytes.data(), bytes.size(), path, directoryOf(path), out, error);
}

}  // namespace fas

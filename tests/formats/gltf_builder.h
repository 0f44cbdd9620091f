#pragma once
// Builds small glTF 2.0 files in memory for the reader tests: a binary buffer of typed arrays,
// the JSON (nlohmann), and either a .gltf with a base64 data URI or a GLB assembled byte by byte.

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace fas::test {

inline std::string base64(const std::vector<uint8_t>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0, b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[v & 63] : '=';
  }
  return out;
}

inline void appendU32(std::vector<uint8_t>& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k)));
}

// GLB container: 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros.
inline std::vector<uint8_t> makeGlb(const std::string& json, const std::vector<uint8_t>& bin) {
  std::string text = json;
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> payload = bin;
  while (payload.size() % 4) payload.push_back(0);
  std::vector<uint8_t> out;
  appendU32(out, 0x46546C67);
  appendU32(out, 2);
  appendU32(out, uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + payload.size())));
  appendU32(out, uint32_t(text.size()));
  appendU32(out, 0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    appendU32(out, uint32_t(payload.size()));
    appendU32(out, 0x004E4942);
    out.insert(out.end(), payload.begin(), payload.end());
  }
  return out;
}

struct GltfBuilder {
  nlohmann::json doc = {{"asset", {{"version", "2.0"}}}};
  std::vector<uint8_t> bin;

  // Appends bytes as a new bufferView (4-byte aligned); returns its index.
  int view(const void* data, size_t size, int stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    nlohmann::json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (stride) v["byteStride"] = stride;
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + size);
    doc["bufferViews"].push_back(v);
    return int(doc["bufferViews"].size() - 1);
  }
  int accessor(int view_index, int component_type, size_t count, const char* type, bool normalized = false,
               size_t byte_offset = 0) {
    nlohmann::json a = {{"bufferView", view_index}, {"componentType", component_type}, {"count", count}, {"type", type}};
    if (normalized) a["normalized"] = true;
    if (byte_offset) a["byteOffset"] = byte_offset;
    doc["accessors"].push_back(a);
    return int(doc["accessors"].size() - 1);
  }
  int floats(const std::vector<float>& values, const char* type, int components) {
    return accessor(view(values.data(), values.size() * 4), 5126, values.size() / size_t(components), type);
  }
  int indices(const std::vector<uint16_t>& values) {
    return accessor(view(values.data(), values.size() * 2), 5123, values.size(), "SCALAR");
  }
  // One mesh with one primitive, instanced by node 0 of scene 0 (the node may carry a transform).
  void primitive(const nlohmann::json& prim, const nlohmann::json& node = nlohmann::json::object()) {
    doc["meshes"].push_back({{"primitives", {prim}}});
    nlohmann::json n = node;
    n["mesh"] = doc["meshes"].size() - 1;
    doc["nodes"].push_back(n);
    doc["scenes"] = {{{"nodes", {0}}}};
    doc["scene"] = 0;
  }
  // .gltf text, the buffer embedded as a data URI.
  std::string gltf() const {
    nlohmann::json d = doc;
    if (!bin.empty())
      d["buffers"] = {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}};
    return d.dump();
  }
  std::vector<uint8_t> glb() const {
    nlohmann::json d = doc;
    if (!bin.empty()) d["buffers"] = {{{"byteLength", bin.size()}}};
    return makeGlb(d.dump(), bin);
  }
};

inline std::vector<uint8_t> bytesOf(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

}  // namespace fas::test

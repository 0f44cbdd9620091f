#pragma once
// A tiny PLY emitter for tests: any elements, any property order and types, lists, in ASCII,
// binary little-endian or binary big-endian. Values are given as doubles and stored in the
// declared type (so pick values the type can hold).

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace fas::test {

enum class PlyEncoding { kAscii, kBinaryLe, kBinaryBe };

struct PlyProp {
  std::string type;  // "float", "uchar", "int16", ...
  std::string name;
  bool list = false;
  std::string count_type = "uchar";
};

struct PlyElement {
  std::string name;
  std::vector<PlyProp> props;
  // rows[r][p]: the values of property p in record r (one for a scalar, the entries for a list).
  std::vector<std::vector<std::vector<double>>> rows;
};

inline size_t plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "double" || t == "float64") return 8;
  return 4;
}

inline void plyPutValue(std::vector<uint8_t>& out, const std::string& t, double v, bool big_endian) {
  uint8_t b[8];
  const size_t n = plyTypeSize(t);
  if (t == "char" || t == "int8") { int8_t x = int8_t(v); std::memcpy(b, &x, 1); }
  else if (t == "uchar" || t == "uint8") { uint8_t x = uint8_t(v); std::memcpy(b, &x, 1); }
  else if (t == "short" || t == "int16") { int16_t x = int16_t(v); std::memcpy(b, &x, 2); }
  else if (t == "ushort" || t == "uint16") { uint16_t x = uint16_t(v); std::memcpy(b, &x, 2); }
  else if (t == "int" || t == "int32") { int32_t x = int32_t(v); std::memcpy(b, &x, 4); }
  else if (t == "uint" || t == "uint32") { uint32_t x = uint32_t(v); std::memcpy(b, &x, 4); }
  else if (t == "float" || t == "float32") { float x = float(v); std::memcpy(b, &x, 4); }
  else { std::memcpy(b, &v, 8); }
  // The tests run on little-endian hosts; big-endian output reverses the bytes.
  if (big_endian)
    for (size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
  out.insert(out.end(), b, b + n);
}

inline std::string plyAsciiValue(const std::string& t, double v) {
  char buf[64];
  if (t == "float" || t == "float32") std::snprintf(buf, sizeof(buf), "%.9g", double(float(v)));
  else if (t == "double" || t == "float64") std::snprintf(buf, sizeof(buf), "%.17g", v);
  else std::snprintf(buf, sizeof(buf), "%lld", static_cast<long long>(v));
  return buf;
}

inline std::string plyHeader(const std::vector<PlyElement>& elements, PlyEncoding enc,
                             const std::vector<std::string>& comments = {}) {
  std::string h = "ply\nformat ";
  h += enc == PlyEncoding::kAscii ? "ascii" : enc == PlyEncoding::kBinaryLe ? "binary_little_endian" : "binary_big_endian";
  h += " 1.0\n";
  for (const std::string& c : comments) h += "comment " + c + "\n";
  for (const PlyElement& e : elements) {
    h += "element " + e.name + " " + std::to_string(e.rows.size()) + "\n";
    for (const PlyProp& p : e.props) {
      if (p.list) h += "property list " + p.count_type + " " + p.type + " " + p.name + "\n";
      else h += "property " + p.type + " " + p.name + "\n";
    }
  }
  return h + "end_header\n";
}

inline std::vector<uint8_t> emitPly(const std::vector<PlyElement>& elements, PlyEncoding enc,
                                    const std::vector<std::string>& comments = {}) {
  const std::string h = plyHeader(elements, enc, comments);
  std::vector<uint8_t> out(h.begin(), h.end());
  const bool be = enc == PlyEncoding::kBinaryBe;
  for (const PlyElement& e : elements) {
    for (const auto& row : e.rows) {
      std::string line;
      for (size_t p = 0; p < e.props.size(); ++p) {
        const PlyProp& prop = e.props[p];
        const std::vector<double>& vals = row[p];
        if (enc == PlyEncoding::kAscii) {
          if (prop.list) line += std::to_string(vals.size()) + " ";
          for (double v : vals) line += plyAsciiValue(prop.type, v) + " ";
        } else {
          if (prop.list) plyPutValue(out, prop.count_type, double(vals.size()), be);
          for (double v : vals) plyPutValue(out, prop.type, v, be);
        }
      }
      if (enc == PlyEncoding::kAscii) {
        if (!line.empty()) line.pop_back();
        line += "\n";
        out.insert(out.end(), line.begin(), line.end());
      }
    }
  }
  return out;
}

inline std::vector<uint8_t> toBytes(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

}  // namespace fas::test

// PLY reader: ASCII, binary_little_endian and binary_big_endian, into fas::InputModel.
//
// Layout of the work:
//   1. parseHeader: the header (at most kPlyMaxHeaderBytes) into elements and properties.
//   2. per element, in file order: `vertex` -> positions/normals/colors/radii/uvs, `face` ->
//      fan-triangulated triangles, `tristrips` -> triangles with alternating winding, anything
//      else skipped (lists included).
//   3. validate: coordinates, radii, normals (same checks and messages for every encoding).
//
// Binary vertex records of fixed size are read in blocks of kBlock records, one tight loop per
// destination component (templated on the stored type and byte order, memcpy loads), with a
// 12-byte memcpy when three float32 components are adjacent in host byte order; each block is
// decoded into a scratch buffer, validated while in cache and appended to the (reserved)
// output arrays, so they are written once. ASCII and variable-size records fill pre-sized
// arrays and are validated in one pass at the end. Nothing is
// allocated before the bytes it describes are known to be present: every element count is
// checked against the bytes left (binary: count * minimum record size; ASCII: count * 2 bytes
// per value), every binary list count against the bytes left, before any loop or allocation.
//
// Bad-input policy (also in docs/input-validation.md):
//
// | input                                                   | outcome                                   |
// |---------------------------------------------------------|-------------------------------------------|
// | no "ply" magic line                                     | error "missing 'ply' magic line"          |
// | no / unknown format line                                | error "missing format line" / "unknown format '<f>'" |
// | header > 1 MiB or without end_header                    | error                                      |
// | unknown header keyword, malformed element/property line | error "header line <n>: ..."              |
// | property type not in the PLY spec (e.g. int64)          | error "unsupported property type '<t>'"   |
// | list count type not an integer type                     | error                                      |
// | duplicate element or property name                      | error                                      |
// | element count larger than the remaining bytes allow     | error "element <e> claims <n> records ..." |
// | element with records but no properties                  | error                                      |
// | binary data ends early                                  | error "<e> <i>: data ends early"           |
// | ASCII: too few / too many values on a record line, missing lines | error "<e> <i> (line <l>): ..."  |
// | ASCII: unparsable number, integer out of its type's range | error                                    |
// | binary list count past the end of the data, negative count | error "<e> <i>: list of <n> entries ..." |
// | no vertex element, 0 vertices, > 2^32-1 vertices        | error                                      |
// | vertex element without x, y or z                        | error "element vertex has no '<c>' property" |
// | NaN/Inf coordinate (also a double that overflows float) | error "vertex <i>: non-finite coordinate"  |
// | radius <= 0 or non-finite                               | error "vertex <i>: radius ... (got <r>)"   |
// | face/strip index < 0 (other than -1 in strips) or >= vertex count | error "face <i>: vertex index <k> out of range (<n> vertices)" |
// | face index list of float type                           | error                                      |
// | zero-length or non-finite normal                        | warning (count); normal set to (0,0,0): the baker re-estimates it |
// | float/integer color outside [0,1] or non-finite          | warning (count); clamped (NaN -> 0)        |
// | normal or color with a component missing (e.g. nx ny only) | warning; attribute ignored              |
// | face with < 3 indices                                   | warning (count); dropped                   |
// | degenerate triangle (repeated index), faces or strips   | warning (count); dropped                   |
// | face element without vertex_indices / vertex_index      | warning; faces ignored                     |
// | data after the last element                             | warning; ignored                           |
// | "comment TextureFile ..."                               | warning; texture not loaded (uvs still read) |
// | alpha channel, unknown vertex properties, other elements | skipped silently                          |

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <string_view>

#include "fas/data/color.h"
#include "fas/formats/io.h"
#include "fas/formats/ply.h"

namespace fas {
namespace {

enum class Type : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

constexpr size_t typeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8: return 1;
    case Type::kInt16:
    case Type::kUint16: return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
  }
  return 0;
}

constexpr bool isIntegerType(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

bool parseType(std::string_view s, Type& t) {
  struct Entry {
    const char* name;
    Type type;
  };
  static constexpr Entry kTypes[] = {
      {"char", Type::kInt8},     {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},   {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16}, {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},   {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32}, {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const Entry& e : kTypes)
    if (s == e.name) {
      t = e.type;
      return true;
    }
  return false;
}

struct Property {
  std::string name;
  Type type = Type::kFloat32;  // item type for lists
  bool is_list = false;
  Type count_type = Type::kUint8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
  bool fixed_size = true;   // no list properties: every record has record_size bytes
  size_t record_size = 0;   // fixed_size: bytes per record
  size_t min_record = 0;    // binary: smallest possible record (lists with zero entries)
  int find(std::string_view n) const {
    for (size_t i = 0; i < props.size(); ++i)
      if (props[i].name == n) return int(i);
    return -1;
  }
};

enum class Encoding { kAscii, kBinaryLe, kBinaryBe };

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  size_t data_offset = 0;
  bool texture_comment = false;
};

// --- byte loads -------------------------------------------------------------------------------

template <class T, bool Swap>
inline T load(const uint8_t* p) {
  if constexpr (Swap && sizeof(T) > 1) {
    uint8_t b[sizeof(T)];
    for (size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  } else {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  }
}

template <bool Swap>
double loadAsDouble(const uint8_t* p, Type t) {
  switch (t) {
    case Type::kInt8: return load<int8_t, Swap>(p);
    case Type::kUint8: return load<uint8_t, Swap>(p);
    case Type::kInt16: return load<int16_t, Swap>(p);
    case Type::kUint16: return load<uint16_t, Swap>(p);
    case Type::kInt32: return load<int32_t, Swap>(p);
    case Type::kUint32: return load<uint32_t, Swap>(p);
    case Type::kFloat32: return load<float, Swap>(p);
    case Type::kFloat64: return load<double, Swap>(p);
  }
  return 0;
}

// Integer types only (list counts and indices).
template <bool Swap>
int64_t loadAsInt(const uint8_t* p, Type t) {
  switch (t) {
    case Type::kInt8: return load<int8_t, Swap>(p);
    case Type::kUint8: return load<uint8_t, Swap>(p);
    case Type::kInt16: return load<int16_t, Swap>(p);
    case Type::kUint16: return load<uint16_t, Swap>(p);
    case Type::kInt32: return load<int32_t, Swap>(p);
    case Type::kUint32: return load<uint32_t, Swap>(p);
    default: return 0;
  }
}

// --- header -----------------------------------------------------------------------------------

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits a header line into whitespace-separated words (at most `max_words`).
size_t splitWords(std::string_view line, std::string_view* words, size_t max_words) {
  size_t n = 0, i = 0;
  while (i < line.size() && n < max_words) {
    while (i < line.size() && isSpace(line[i])) ++i;
    if (i >= line.size()) break;
    size_t j = i;
    while (j < line.size() && !isSpace(line[j])) ++j;
    words[n++] = line.substr(i, j - i);
    i = j;
  }
  return n;
}

bool parseHeader(const uint8_t* data, size_t size, const std::string& name, Header& header,
                 std::string& error) {
  const char* text = reinterpret_cast<const char*>(data);
  const size_t limit = std::min(size, kPlyMaxHeaderBytes);
  size_t pos = 0;
  size_t line_no = 0;
  bool have_format = false;
  auto fail = [&](const std::string& problem) {
    error = name + ": " + problem;
    return false;
  };
  auto lineFail = [&](const std::string& problem) {
    return fail("header line " + std::to_string(line_no) + ": " + problem);
  };
  while (true) {
    if (pos >= limit) {
      if (size > kPlyMaxHeaderBytes)
        return fail("header longer than " + std::to_string(kPlyMaxHeaderBytes) +
                    " bytes (no end_header within the limit)");
      return fail(line_no == 0 ? "missing 'ply' magic line" : "header has no end_header line");
    }
    const void* nl = std::memchr(text + pos, '\n', limit - pos);
    if (!nl) {
      if (line_no == 0) return fail("missing 'ply' magic line");
      if (size > kPlyMaxHeaderBytes)
        return fail("header longer than " + std::to_string(kPlyMaxHeaderBytes) +
                    " bytes (no end_header within the limit)");
      return fail("header has no end_header line");
    }
    const size_t end = size_t(static_cast<const char*>(nl) - text);
    std::string_view line(text + pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != "ply") return fail("missing 'ply' magic line");
      continue;
    }
    std::string_view w[6];
    const size_t n = splitWords(line, w, 6);
    if (n == 0) continue;  // blank header line: harmless
    if (w[0] == "comment" || w[0] == "obj_info") {
      if (n >= 2 && (w[1] == "TextureFile" || w[1] == "texturefile")) header.texture_comment = true;
      continue;
    }
    if (line_no == 2 || !have_format) {
      if (w[0] != "format") return fail("missing format line");
      if (n < 2) return lineFail("format line without a format");
      if (w[1] == "ascii") header.encoding = Encoding::kAscii;
      else if (w[1] == "binary_little_endian") header.encoding = Encoding::kBinaryLe;
      else if (w[1] == "binary_big_endian") header.encoding = Encoding::kBinaryBe;
      else return fail("unknown format '" + std::string(w[1]) + "'");
      have_format = true;
      continue;
    }
    if (w[0] == "end_header") break;
    if (w[0] == "format") return lineFail("second format line");
    if (w[0] == "element") {
      if (n != 3) return lineFail("expected 'element <name> <count>'");
      Element e;
      e.name = std::string(w[1]);
      const auto r = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (r.ec != std::errc() || r.ptr != w[2].data() + w[2].size())
        return lineFail("invalid element count '" + std::string(w[2]) + "'");
      for (const Element& other : header.elements)
        if (other.name == e.name) return lineFail("duplicate element '" + e.name + "'");
      header.elements.push_back(std::move(e));
      continue;
    }
    if (w[0] == "property") {
      if (header.elements.empty()) return lineFail("property before any element");
      Element& e = header.elements.back();
      Property p;
      if (n >= 2 && w[1] == "list") {
        if (n != 5) return lineFail("expected 'property list <count type> <item type> <name>'");
        if (!parseType(w[2], p.count_type))
          return lineFail("unsupported property type '" + std::string(w[2]) + "'");
        if (!isIntegerType(p.count_type))
          return lineFail("list count type '" + std::string(w[2]) + "' is not an integer type");
        if (!parseType(w[3], p.type))
          return lineFail("unsupported property type '" + std::string(w[3]) + "'");
        p.is_list = true;
        p.name = std::string(w[4]);
      } else {
        if (n != 3) return lineFail("expected 'property <type> <name>'");
        if (!parseType(w[1], p.type))
          return lineFail("unsupported property type '" + std::string(w[1]) + "'");
        p.name = std::string(w[2]);
      }
      if (e.find(p.name) >= 0)
        return lineFail("duplicate property '" + p.name + "' in element '" + e.name + "'");
      e.props.push_back(std::move(p));
      continue;
    }
    return lineFail("unknown header keyword '" + std::string(w[0]) + "'");
  }
  if (!have_format) return fail("missing format line");
  header.data_offset = pos;
  for (Element& e : header.elements) {
    for (const Property& p : e.props) {
      if (p.is_list) {
        e.fixed_size = false;
        e.min_record += typeSize(p.count_type);
      } else {
        e.record_size += typeSize(p.type);
        e.min_record += typeSize(p.type);
      }
    }
    if (!e.fixed_size) e.record_size = 0;
    if (e.count > 0 && e.props.empty())
      return fail("element '" + e.name + "' has " + std::to_string(e.count) +
                  " records but no properties");
  }
  return true;
}

// --- what the vertex element holds ------------------------------------------------------------

enum class Target : uint8_t { kPosition, kNormal, kColor, kRadius, kUv };

struct Column {
  int prop = -1;            // property index in the element
  Target target = Target::kPosition;
  float* dst = nullptr;     // first record's destination (null on the appending fast path)
  size_t dst_stride = 0;    // floats between records
  size_t component = 0;     // 0..dst_stride-1
};

struct VertexLayout {
  int pos[3] = {-1, -1, -1};
  int normal[3] = {-1, -1, -1};
  int color[3] = {-1, -1, -1};
  int radius = -1;
  int uv[2] = {-1, -1};
};

int findAny(const Element& e, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const int i = e.find(n);
    if (i >= 0 && !e.props[size_t(i)].is_list) return i;
  }
  return -1;
}

// Finds a group of properties named by one of several naming schemes; all or nothing.
template <size_t N>
bool findGroup(const Element& e, std::initializer_list<std::array<const char*, N>> schemes, int (&out)[N],
               bool& partial) {
  for (const auto& scheme : schemes) {
    int idx[N];
    size_t found = 0;
    for (size_t c = 0; c < N; ++c) {
      const int i = e.find(scheme[c]);
      idx[c] = (i >= 0 && !e.props[size_t(i)].is_list) ? i : -1;
      found += idx[c] >= 0;
    }
    if (found == N) {
      for (size_t c = 0; c < N; ++c) out[c] = idx[c];
      return true;
    }
    if (found > 0) partial = true;
  }
  return false;
}

// sRGB byte -> linear, computed once.
const float* srgbByteTable() {
  static const auto table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[size_t(i)] = srgbByteToLinear(uint8_t(i));
    return t;
  }();
  return table.data();
}

// Color channel stored as `t` (value `v`) -> sRGB-encoded [0,1] (clamped, counted).
inline float colorUnit(double v, Type t, uint64_t& clamped) {
  double u = v;
  if (t == Type::kUint16) u = v / 65535.0;
  else if (isIntegerType(t)) u = v / 255.0;
  if (!(u >= 0.0 && u <= 1.0)) {
    ++clamped;
    u = u > 1.0 ? 1.0 : 0.0;  // NaN -> 0
  }
  return float(u);
}

// --- binary -----------------------------------------------------------------------------------

template <class T, bool Swap>
void convertColumn(float* dst, size_t dst_stride, const uint8_t* src, size_t src_stride, size_t n) {
  for (size_t i = 0; i < n; ++i) dst[i * dst_stride] = float(load<T, Swap>(src + i * src_stride));
}

template <bool Swap>
void convertColumnAny(Type t, float* dst, size_t dst_stride, const uint8_t* src, size_t src_stride,
                      size_t n) {
  switch (t) {
    case Type::kInt8: return convertColumn<int8_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kUint8: return convertColumn<uint8_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kInt16: return convertColumn<int16_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kUint16: return convertColumn<uint16_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kInt32: return convertColumn<int32_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kUint32: return convertColumn<uint32_t, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kFloat32: return convertColumn<float, Swap>(dst, dst_stride, src, src_stride, n);
    case Type::kFloat64: return convertColumn<double, Swap>(dst, dst_stride, src, src_stride, n);
  }
}

template <bool Swap>
void convertColorColumn(Type t, float* dst, size_t dst_stride, const uint8_t* src, size_t src_stride,
                        size_t n, uint64_t& clamped) {
  if (t == Type::kUint8) {
    const float* table = srgbByteTable();
    for (size_t i = 0; i < n; ++i) dst[i * dst_stride] = table[src[i * src_stride]];
    return;
  }
  for (size_t i = 0; i < n; ++i)
    dst[i * dst_stride] = srgbToLinear(colorUnit(loadAsDouble<Swap>(src + i * src_stride, t), t, clamped));
}

// Fan triangulation of one face: (i0, i1, i2), (i0, i2, i3), ...
struct FanSink {
  uint64_t k = 0;
  uint32_t first = 0, prev = 0;
};
// Triangle strip: strip-local triangle j is (v_j, v_j+1, v_j+2) for even j and
// (v_j+1, v_j, v_j+2) for odd j, so every triangle keeps the strip's orientation. -1 ends a strip.
struct StripSink {
  uint64_t k = 0;  // vertices in the current strip
  uint32_t a = 0, b = 0;
};

class Reader {
 public:
  Reader(const uint8_t* data, size_t size, const std::string& name, const Header& header,
         InputModel& model, PlyReadStats& stats, std::string& error)
      : data_(data), size_(size), name_(name), header_(header), model_(model), stats_(stats),
        error_(error), pos_(header.data_offset) {}

  bool run();

 private:
  bool fail(const std::string& problem) {
    error_ = name_ + ": " + problem;
    return false;
  }
  bool recordFail(const Element& e, uint64_t i, const std::string& problem) {
    return fail(e.name + " " + std::to_string(i) + ": " + problem);
  }
  bool checkCount(const Element& e);
  bool setupVertices(const Element& e, bool append);
  template <bool Swap>
  bool readBinary(const Element& e);
  template <bool Swap>
  bool readVerticesBinary(const Element& e);
  template <bool Swap, class Sink>
  bool readListsBinary(const Element& e, int list_prop, Sink& sink);
  bool readAscii(const Element& e);
  // Coordinates and radii of vertices [begin, end) (errors), normals (zeroed, counted).
  bool validate(size_t begin, size_t end);

  void addTriangle(uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) {
      ++stats_.degenerate_dropped;
      return;
    }
    model_.triangles.insert(model_.triangles.end(), {a, b, c});
  }
  bool checkIndex(const Element& e, uint64_t r, int64_t v) {
    if (v < 0 || uint64_t(v) >= vertex_count_)
      return recordFail(e, r, "vertex index " + std::to_string(v) + " out of range (" +
                                  std::to_string(vertex_count_) + " vertices)");
    return true;
  }
  // Entry v of face r's index list.
  bool faceIndex(FanSink& fan, const Element& e, uint64_t r, int64_t v) {
    if (!checkIndex(e, r, v)) return false;
    const uint32_t u = uint32_t(v);
    if (fan.k == 0) {
      fan.first = u;
    } else if (fan.k >= 2) {
      ++stats_.face_triangles;
      addTriangle(fan.first, fan.prev, u);
    }
    fan.prev = u;
    ++fan.k;
    return true;
  }
  void faceEnd(uint64_t count) {
    ++polygons_;
    if (count < 3) ++stats_.short_faces_dropped;
  }
  // Entry v of a tristrips record's index list.
  bool stripIndex(StripSink& strip, const Element& e, uint64_t r, int64_t v) {
    if (v == -1) {
      strip.k = 0;
      return true;
    }
    if (!checkIndex(e, r, v)) return false;
    const uint32_t u = uint32_t(v);
    if (strip.k == 0) ++stats_.strips;
    if (strip.k >= 2) {
      ++stats_.strip_triangles;
      if (strip.k % 2 == 0) addTriangle(strip.a, strip.b, u);
      else addTriangle(strip.b, strip.a, u);
    }
    strip.a = strip.b;
    strip.b = u;
    ++strip.k;
    return true;
  }

  const uint8_t* data_;
  size_t size_;
  const std::string& name_;
  const Header& header_;
  InputModel& model_;
  PlyReadStats& stats_;
  std::string& error_;
  size_t pos_;
  uint64_t vertex_count_ = 0;
  std::vector<Column> columns_;
  uint64_t polygons_ = 0;
  bool vertices_validated_ = false;  // the binary fast path validates block by block
  size_t line_no_ = 0;  // ASCII: number of the line last read (1-based, header included)

 public:
  uint64_t polygons() const { return polygons_; }
  std::vector<std::string> warnings;
};

bool Reader::checkCount(const Element& e) {
  const size_t left = size_ - std::min(pos_, size_);
  if (header_.encoding == Encoding::kAscii) {
    // Each record needs at least one character and one separator per value (a list at least its
    // count); only the very last record may lack its newline.
    const uint64_t per = 2 * e.props.size();
    if (e.count > 0 && e.count > (uint64_t(left) + 1) / per)
      return fail("element " + e.name + " claims " + std::to_string(e.count) + " records but only " +
                  std::to_string(left) + " bytes of data remain");
  } else {
    if (e.count > 0 && e.count > uint64_t(left) / e.min_record)
      return fail("element " + e.name + " claims " + std::to_string(e.count) + " records but only " +
                  std::to_string(left) + " bytes of data remain");
  }
  return true;
}

bool Reader::setupVertices(const Element& e, bool append) {
  if (e.count == 0) return fail("no vertices (element vertex has count 0)");
  if (e.count > std::numeric_limits<uint32_t>::max())
    return fail("too many vertices (" + std::to_string(e.count) + "; at most 4294967295)");
  VertexLayout l;
  static const char* kAxes[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c) {
    l.pos[c] = findAny(e, {kAxes[c]});
    if (l.pos[c] < 0) return fail(std::string("element vertex has no '") + kAxes[c] + "' property");
  }
  bool partial = false;
  findGroup<3>(e, {{"nx", "ny", "nz"}, {"normal_x", "normal_y", "normal_z"}}, l.normal, partial);
  if (partial && l.normal[0] < 0) warnings.push_back("incomplete normal properties ignored");
  partial = false;
  findGroup<3>(e, {{"red", "green", "blue"}, {"r", "g", "b"}, {"diffuse_red", "diffuse_green", "diffuse_blue"}},
               l.color, partial);
  if (partial && l.color[0] < 0) warnings.push_back("incomplete color properties ignored");
  l.radius = findAny(e, {"radius", "surfel_radius", "splat_radius"});
  partial = false;
  findGroup<2>(e, {{"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}}, l.uv,
               partial);
  if (partial && l.uv[0] < 0) warnings.push_back("incomplete texture coordinate properties ignored");

  // Counts were checked against the bytes present, so these sizes are backed by real data.
  vertex_count_ = e.count;
  const size_t n = size_t(e.count);
  auto add = [&](std::vector<float>& v, Target target, const int* props, size_t comps) {
    if (append) v.reserve(comps * n);
    else v.resize(comps * n);
    for (size_t c = 0; c < comps; ++c)
      columns_.push_back({props[c], target, append ? nullptr : v.data() + c, comps, c});
  };
  add(model_.positions, Target::kPosition, l.pos, 3);
  if (l.normal[0] >= 0) add(model_.normals, Target::kNormal, l.normal, 3);
  if (l.color[0] >= 0) add(model_.colors, Target::kColor, l.color, 3);
  if (l.radius >= 0) add(model_.radii, Target::kRadius, &l.radius, 1);
  if (l.uv[0] >= 0) add(model_.uvs, Target::kUv, l.uv, 2);
  return true;
}

template <bool Swap>
bool Reader::readVerticesBinary(const Element& e) {
  const size_t n = size_t(e.count);
  if (e.fixed_size) {
    const size_t stride = e.record_size;
    if (n > (size_ - pos_) / stride) {
      const uint64_t whole = (size_ - pos_) / stride;
      return recordFail(e, whole, "data ends early (" + std::to_string(whole) + " of " +
                                      std::to_string(n) + " records present)");
    }
    std::vector<size_t> offsets(e.props.size());
    for (size_t i = 0, o = 0; i < e.props.size(); ++i) {
      offsets[i] = o;
      o += typeSize(e.props[i].type);
    }
    // Groups of three adjacent float32 (host order) columns become one 12-byte copy.
    struct Op {
      size_t first_column;
      size_t count;  // 3: memcpy triple, 1: single column
    };
    std::vector<Op> ops;
    for (size_t c = 0; c < columns_.size();) {
      const Column& col = columns_[c];
      const bool triple = !Swap && c + 2 < columns_.size() && col.target != Target::kColor &&
                          columns_[c + 1].target == col.target && columns_[c + 2].target == col.target &&
                          col.dst_stride == 3;
      bool adjacent = triple;
      for (size_t k = 0; adjacent && k < 3; ++k) {
        const Property& p = e.props[size_t(columns_[c + k].prop)];
        adjacent = p.type == Type::kFloat32 && offsets[size_t(columns_[c + k].prop)] == offsets[size_t(col.prop)] + 4 * k;
      }
      if (adjacent) {
        ops.push_back({c, 3});
        c += 3;
      } else {
        ops.push_back({c, 1});
        c += 1;
      }
    }
    // Each block is decoded into a small scratch buffer (stays in L1/L2), validated there and
    // appended, so the output arrays are written once and never zero-filled.
    constexpr size_t kBlock = 1024;
    constexpr size_t kScratchBase[5] = {0, 3 * kBlock, 6 * kBlock, 9 * kBlock, 10 * kBlock};
    std::vector<float> scratch(12 * kBlock);
    std::vector<float>* outputs[5] = {&model_.positions, &model_.normals, &model_.colors, &model_.radii,
                                      &model_.uvs};
    bool present[5] = {};
    for (const Column& col : columns_) present[size_t(col.target)] = true;
    const uint8_t* base = data_ + pos_;
    for (size_t r0 = 0; r0 < n; r0 += kBlock) {
      const size_t m = std::min(kBlock, n - r0);
      const uint8_t* src = base + r0 * stride;
      for (const Op& op : ops) {
        const Column& col = columns_[op.first_column];
        const size_t off = offsets[size_t(col.prop)];
        float* dst = scratch.data() + kScratchBase[size_t(col.target)] + col.component;
        if (op.count == 3) {
          for (size_t i = 0; i < m; ++i) std::memcpy(dst + 3 * i, src + i * stride + off, 12);
        } else if (col.target == Target::kColor) {
          convertColorColumn<Swap>(e.props[size_t(col.prop)].type, dst, col.dst_stride, src + off, stride, m,
                                   stats_.colors_clamped);
        } else {
          convertColumnAny<Swap>(e.props[size_t(col.prop)].type, dst, col.dst_stride, src + off, stride, m);
        }
      }
      static constexpr size_t kComponents[5] = {3, 3, 3, 1, 2};
      for (size_t t = 0; t < 5; ++t) {
        if (!present[t]) continue;
        const float* from = scratch.data() + kScratchBase[t];
        outputs[t]->insert(outputs[t]->end(), from, from + kComponents[t] * m);
      }
      if (!validate(r0, r0 + m)) return false;
    }
    vertices_validated_ = true;
    pos_ += n * stride;
    return true;
  }
  // Records with list properties: walk each record, then convert its columns one value at a time.
  std::vector<size_t> offsets(e.props.size());
  for (size_t r = 0; r < n; ++r) {
    size_t o = pos_;
    for (size_t i = 0; i < e.props.size(); ++i) {
      const Property& p = e.props[i];
      offsets[i] = o;
      if (p.is_list) {
        const size_t cs = typeSize(p.count_type);
        if (size_ - o < cs) return recordFail(e, r, "data ends early");
        const int64_t count = loadAsInt<Swap>(data_ + o, p.count_type);
        o += cs;
        if (count < 0) return recordFail(e, r, "negative list count " + std::to_string(count));
        if (uint64_t(count) > (size_ - o) / typeSize(p.type))
          return recordFail(e, r, "list of " + std::to_string(count) + " entries runs past the end of the data");
        o += size_t(count) * typeSize(p.type);
      } else {
        if (size_ - o < typeSize(p.type)) return recordFail(e, r, "data ends early");
        o += typeSize(p.type);
      }
    }
    for (const Column& col : columns_) {
      float* dst = col.dst + r * col.dst_stride;
      const Type t = e.props[size_t(col.prop)].type;
      if (col.target == Target::kColor)
        convertColorColumn<Swap>(t, dst, 1, data_ + offsets[size_t(col.prop)], 0, 1, stats_.colors_clamped);
      else
        convertColumnAny<Swap>(t, dst, 1, data_ + offsets[size_t(col.prop)], 0, 1);
    }
    pos_ = o;
  }
  return true;
}

// Reads every record of a face-like element; the list property `list_prop` (or -1: none) goes
// to sink(record, count, loadIndex) where loadIndex(k) gives entry k as int64.
template <bool Swap, class Sink>
bool Reader::readListsBinary(const Element& e, int list_prop, Sink& sink) {
  const size_t n = size_t(e.count);
  if (n == 0) return true;  // also covers elements without properties (record_size 0)
  if (e.fixed_size) {
    if (n > (size_ - pos_) / e.record_size) {
      const uint64_t whole = (size_ - pos_) / e.record_size;
      return recordFail(e, whole, "data ends early");
    }
    pos_ += n * e.record_size;
    return true;
  }
  for (size_t r = 0; r < n; ++r) {
    for (size_t i = 0; i < e.props.size(); ++i) {
      const Property& p = e.props[i];
      if (!p.is_list) {
        if (size_ - pos_ < typeSize(p.type)) return recordFail(e, r, "data ends early");
        pos_ += typeSize(p.type);
        continue;
      }
      const size_t cs = typeSize(p.count_type);
      if (size_ - pos_ < cs) return recordFail(e, r, "data ends early");
      const int64_t count = loadAsInt<Swap>(data_ + pos_, p.count_type);
      pos_ += cs;
      if (count < 0) return recordFail(e, r, "negative list count " + std::to_string(count));
      const size_t is = typeSize(p.type);
      if (uint64_t(count) > (size_ - pos_) / is)
        return recordFail(e, r, "list of " + std::to_string(count) + " entries runs past the end of the data");
      if (int(i) == list_prop) {
        const uint8_t* items = data_ + pos_;
        const Type t = p.type;
        if (!sink(r, uint64_t(count), [&](uint64_t k) { return loadAsInt<Swap>(items + k * is, t); }))
          return false;
      }
      pos_ += size_t(count) * is;
    }
  }
  return true;
}

// --- ASCII ------------------------------------------------------------------------------------

struct AsciiLine {
  std::string_view text;
  size_t pos = 0;
  bool next(std::string_view& token) {
    while (pos < text.size() && isSpace(text[pos])) ++pos;
    if (pos >= text.size()) return false;
    const size_t start = pos;
    while (pos < text.size() && !isSpace(text[pos])) ++pos;
    token = text.substr(start, pos - start);
    return true;
  }
};

bool parseAsciiValue(std::string_view tok, Type t, double& value) {
  const char* b = tok.data();
  const char* end = b + tok.size();
  if (b != end && *b == '+') ++b;  // from_chars rejects a leading '+'
  if (t == Type::kFloat32) {
    float f;
    const auto r = std::from_chars(b, end, f);
    if (r.ec != std::errc() || r.ptr != end) return false;
    value = f;
    return true;
  }
  if (t == Type::kFloat64) {
    const auto r = std::from_chars(b, end, value);
    return r.ec == std::errc() && r.ptr == end;
  }
  int64_t v;
  const auto r = std::from_chars(b, end, v);
  if (r.ec != std::errc() || r.ptr != end) return false;
  int64_t lo = 0, hi = 0;
  switch (t) {
    case Type::kInt8: lo = INT8_MIN, hi = INT8_MAX; break;
    case Type::kUint8: lo = 0, hi = UINT8_MAX; break;
    case Type::kInt16: lo = INT16_MIN, hi = INT16_MAX; break;
    case Type::kUint16: lo = 0, hi = UINT16_MAX; break;
    case Type::kInt32: lo = INT32_MIN, hi = INT32_MAX; break;
    case Type::kUint32: lo = 0, hi = UINT32_MAX; break;
    default: break;
  }
  if (v < lo || v > hi) return false;
  value = double(v);
  return true;
}

const char* typeName(Type t) {
  switch (t) {
    case Type::kInt8: return "char";
    case Type::kUint8: return "uchar";
    case Type::kInt16: return "short";
    case Type::kUint16: return "ushort";
    case Type::kInt32: return "int";
    case Type::kUint32: return "uint";
    case Type::kFloat32: return "float";
    case Type::kFloat64: return "double";
  }
  return "?";
}

}  // namespace


bool Reader::readAscii(const Element& e) {
  const char* text = reinterpret_cast<const char*>(data_);
  const bool is_vertex = e.name == "vertex";
  const bool is_face = e.name == "face";
  const bool is_strip = e.name == "tristrips";
  int list_prop = -1;
  if (is_face) {
    list_prop = e.find("vertex_indices");
    if (list_prop < 0 || !e.props[size_t(list_prop)].is_list) list_prop = e.find("vertex_index");
    if (list_prop >= 0 && !e.props[size_t(list_prop)].is_list) list_prop = -1;
  } else if (is_strip) {
    list_prop = e.find("vertex_indices");
    if (list_prop >= 0 && !e.props[size_t(list_prop)].is_list) list_prop = -1;
  }
  std::vector<int> column_of(e.props.size(), -1);
  if (is_vertex)
    for (size_t c = 0; c < columns_.size(); ++c) column_of[size_t(columns_[c].prop)] = int(c);
  StripSink strip;
  for (uint64_t r = 0; r < e.count; ++r) {
    // Next non-blank line.
    AsciiLine line;
    while (true) {
      if (pos_ >= size_)
        return recordFail(e, r, "file ends early (" + std::to_string(r) + " of " + std::to_string(e.count) +
                                    " records present)");
      const void* nl = std::memchr(text + pos_, '\n', size_ - pos_);
      const size_t end = nl ? size_t(static_cast<const char*>(nl) - text) : size_;
      line.text = std::string_view(text + pos_, end - pos_);
      pos_ = nl ? end + 1 : size_;
      ++line_no_;
      std::string_view probe;
      AsciiLine copy = line;
      if (copy.next(probe)) break;
    }
    auto where = [&] { return " (line " + std::to_string(line_no_) + ")"; };
    auto lfail = [&](const std::string& problem) { return recordFail(e, r, problem); };
    FanSink fan;
    strip.k = 0;  // a record's strips never continue into the next record
    for (size_t i = 0; i < e.props.size(); ++i) {
      const Property& p = e.props[i];
      std::string_view tok;
      if (!p.is_list) {
        if (!line.next(tok)) return lfail("too few values" + where());
        double v;
        if (!parseAsciiValue(tok, p.type, v))
          return lfail("invalid " + std::string(typeName(p.type)) + " value '" + std::string(tok) + "'" + where());
        const int c = column_of[i];
        if (c >= 0) {
          const Column& col = columns_[size_t(c)];
          float* dst = col.dst + r * col.dst_stride;
          *dst = col.target == Target::kColor ? srgbToLinear(colorUnit(v, p.type, stats_.colors_clamped))
                                              : float(v);
        }
        continue;
      }
      if (!line.next(tok)) return lfail("too few values" + where());
      double cv;
      if (!parseAsciiValue(tok, p.count_type, cv))
        return lfail("invalid list count '" + std::string(tok) + "'" + where());
      if (cv < 0) return lfail("negative list count " + std::string(tok) + where());
      const uint64_t count = uint64_t(cv);
      const bool wanted = int(i) == list_prop;
      if (wanted && !isIntegerType(p.type))
        return fail("element " + e.name + ": index list '" + p.name + "' has non-integer type " + typeName(p.type));
      for (uint64_t k = 0; k < count; ++k) {
        if (!line.next(tok))
          return lfail("list claims " + std::to_string(count) + " entries but the line has " + std::to_string(k) +
                       where());
        double v;
        if (!parseAsciiValue(tok, p.type, v))
          return lfail("invalid " + std::string(typeName(p.type)) + " value '" + std::string(tok) + "'" + where());
        if (!wanted) continue;
        const int64_t idx = int64_t(v);
        if (!(is_strip ? stripIndex(strip, e, r, idx) : faceIndex(fan, e, r, idx))) return false;
      }
      if (wanted && is_face) faceEnd(count);
    }
    std::string_view extra;
    if (line.next(extra)) return lfail("more values than the header declares" + where());
  }
  return true;
}

template <bool Swap>
bool Reader::readBinary(const Element& e) {
  if (e.name == "vertex") return readVerticesBinary<Swap>(e);
  int list_prop = -1;
  const bool is_face = e.name == "face";
  const bool is_strip = e.name == "tristrips";
  if (is_face) {
    list_prop = e.find("vertex_indices");
    if (list_prop < 0 || !e.props[size_t(list_prop)].is_list) list_prop = e.find("vertex_index");
  } else if (is_strip) {
    list_prop = e.find("vertex_indices");
  }
  if (list_prop >= 0 && !e.props[size_t(list_prop)].is_list) list_prop = -1;
  if (list_prop >= 0 && !isIntegerType(e.props[size_t(list_prop)].type))
    return fail("element " + e.name + ": index list '" + e.props[size_t(list_prop)].name +
                "' has non-integer type " + typeName(e.props[size_t(list_prop)].type));
  if (is_face && list_prop >= 0) {
    // Most faces are triangles; the count was checked against the bytes present.
    model_.triangles.reserve(model_.triangles.size() + 3 * size_t(e.count));
    auto sink = [&](uint64_t r, uint64_t count, auto&& index) {
      FanSink fan;
      for (uint64_t k = 0; k < count; ++k)
        if (!faceIndex(fan, e, r, index(k))) return false;
      faceEnd(count);
      return true;
    };
    return readListsBinary<Swap>(e, list_prop, sink);
  }
  if (is_strip && list_prop >= 0) {
    auto sink = [&](uint64_t r, uint64_t count, auto&& index) {
      StripSink strip;  // a record's strips never continue into the next record
      model_.triangles.reserve(model_.triangles.size() + 3 * size_t(count));  // count is backed by bytes
      for (uint64_t k = 0; k < count; ++k)
        if (!stripIndex(strip, e, r, index(k))) return false;
      return true;
    };
    return readListsBinary<Swap>(e, list_prop, sink);
  }
  auto none = [](uint64_t, uint64_t, auto&&) { return true; };
  return readListsBinary<Swap>(e, -1, none);
}

bool Reader::validate(size_t begin, size_t end) {
  const float* p = model_.positions.data();
  for (size_t i = begin; i < end; ++i)
    if (!std::isfinite(p[3 * i]) || !std::isfinite(p[3 * i + 1]) || !std::isfinite(p[3 * i + 2]))
      return fail("vertex " + std::to_string(i) + ": non-finite coordinate");
  for (size_t i = begin; i < end && !model_.radii.empty(); ++i) {
    const float r = model_.radii[i];
    if (!(std::isfinite(r) && r > 0.f)) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%g", double(r));
      return fail("vertex " + std::to_string(i) + ": radius must be finite and > 0 (got " + buf + ")");
    }
  }
  float* nrm = model_.normals.data();
  for (size_t i = begin; i < end && !model_.normals.empty(); ++i) {
    float* v = nrm + 3 * i;
    const bool finite = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
    if (!finite || (v[0] == 0.f && v[1] == 0.f && v[2] == 0.f)) {
      ++stats_.normals_zeroed;
      v[0] = v[1] = v[2] = 0.f;
    }
  }
  return true;
}

bool Reader::run() {
  const Element* vertex = nullptr;
  for (const Element& e : header_.elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) return fail("no 'vertex' element");
  // Checked against all the data before the arrays are sized; again at its turn below.
  // Fixed-size binary vertices are appended block by block (no zero-filled arrays first).
  const bool append = header_.encoding != Encoding::kAscii && vertex->fixed_size;
  if (!checkCount(*vertex) || !setupVertices(*vertex, append)) return false;
  for (const Element& e : header_.elements) {
    if (e.name == "face" || e.name == "tristrips") {
      int lp = e.find("vertex_indices");
      if (lp < 0 && e.name == "face") lp = e.find("vertex_index");
      if ((lp < 0 || !e.props[size_t(lp)].is_list) && e.count > 0)
        warnings.push_back("element " + e.name + " has no vertex_indices list; its " + std::to_string(e.count) +
                           " records are ignored");
    }
  }
  line_no_ = 0;
  // Count the header lines for ASCII line numbers.
  for (size_t i = 0; i < header_.data_offset; ++i) line_no_ += data_[i] == '\n';
  for (const Element& e : header_.elements) {
    if (!checkCount(e)) return false;
    bool ok;
    switch (header_.encoding) {
      case Encoding::kAscii: ok = readAscii(e); break;
      case Encoding::kBinaryLe:
        ok = std::endian::native == std::endian::little ? readBinary<false>(e) : readBinary<true>(e);
        break;
      default: ok = std::endian::native == std::endian::big ? readBinary<false>(e) : readBinary<true>(e); break;
    }
    if (!ok) return false;
  }
  if (pos_ < size_) {
    bool trailing = true;
    if (header_.encoding == Encoding::kAscii) {
      trailing = false;
      for (size_t i = pos_; i < size_ && !trailing; ++i)
        trailing = !(isSpace(char(data_[i])) || data_[i] == '\n' || data_[i] == 0);
    }
    if (trailing) warnings.push_back(std::to_string(size_ - pos_) + " bytes after the last element ignored");
  }
  return vertices_validated_ || validate(0, model_.vertexCount());
}

bool readPlyFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                       ReadReport& report, std::string& error, PlyReadStats* stats_out) {
  model = InputModel{};
  report = ReadReport{};
  report.file_bytes = size;
  Header header;
  if (!parseHeader(data, size, name, header, error)) return false;
  report.format = header.encoding == Encoding::kAscii      ? "ply-ascii"
                  : header.encoding == Encoding::kBinaryLe ? "ply-binary-le"
                                                           : "ply-binary-be";
  PlyReadStats stats;
  Reader reader(data, size, name, header, model, stats, error);
  if (!reader.run()) {
    model = InputModel{};
    return false;
  }
  report.vertices = model.vertexCount();
  report.faces = reader.polygons() + stats.strips;
  report.triangles = model.triangleCount();
  report.attributes.push_back("position");
  if (!model.normals.empty()) report.attributes.push_back("normal");
  if (!model.colors.empty()) report.attributes.push_back("color");
  if (!model.radii.empty()) report.attributes.push_back("radius");
  if (!model.uvs.empty()) {
    report.attributes.push_back("uv");
    // PLY texture coordinates have v up (OpenGL); InputModel uses glTF's v down.
    for (size_t i = 1; i < model.uvs.size(); i += 2) model.uvs[i] = 1.f - model.uvs[i];
  }
  report.warnings = std::move(reader.warnings);
  // Warnings carry no file name: they sit in the report of that file (as in the other readers).
  auto warn = [&](uint64_t count, const std::string& what) {
    if (count > 0) report.warnings.push_back(std::to_string(count) + " " + what);
  };
  warn(stats.normals_zeroed, "zero-length or non-finite normals set to (0, 0, 0) for re-estimation");
  warn(stats.colors_clamped, "color values outside [0, 1] clamped");
  warn(stats.short_faces_dropped, "faces with fewer than 3 vertices dropped");
  warn(stats.degenerate_dropped, "degenerate triangles (repeated vertex index) dropped");
  if (header.texture_comment)
    report.warnings.push_back("TextureFile comment ignored (PLY textures are not loaded)");
  if (stats_out) *stats_out = stats;
  return true;
}

bool readPly(const std::string& path, InputModel& model, ReadReport& report, std::string& error,
             PlyReadStats* stats) {
  model = InputModel{};
  report = ReadReport{};
  std::vector<uint8_t> bytes;
  if (!readModelFileBytes(path, bytes, error)) return false;
  report.file_bytes = bytes.size();
  return readPlyFromMemory(bytes.data(), bytes.size(), path, model, report, error, stats);
}

}  // namespace fas

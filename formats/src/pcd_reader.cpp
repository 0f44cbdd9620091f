// PCD reader (Point Cloud Library format, v0.5-0.7) into fas::InputModel.
//
// Layout of the work:
//   1. parseHeader: the lines up to DATA (at most kPcdMaxHeaderBytes) into fields, counts,
//      WIDTH/HEIGHT/POINTS, VIEWPOINT and the encoding.
//   2. the data: ascii (one point per line), binary (records of the fields in order) or
//      binary_compressed (LZF over the fields one after another: all x, then all y, ...). Every
//      size is checked against the bytes present before anything is allocated.
//   3. per point: x y z (any numeric type, to float), normal_x/y/z, rgb/rgba (4 bytes, packed
//      0x??RRGGBB); points with a non-finite coordinate are dropped.
//
// Bad-input policy (also in docs/input-validation.md):
//
// | input                                                      | outcome                                    |
// |------------------------------------------------------------|--------------------------------------------|
// | header > 1 MiB or without a DATA line                      | error                                       |
// | unknown keyword, malformed number, SIZE/TYPE/COUNT count   | error "header line <n>: ..."               |
// |   differing from FIELDS, TYPE not I/U/F, invalid SIZE      |                                            |
// | duplicate field name (other than the padding name "_")     | error                                       |
// | HEIGHT x WIDTH differing from POINTS, 0 or > 2^32-1 points | error                                       |
// | no x, y or z field                                         | error "no '<c>' field"                     |
// | DATA other than ascii / binary / binary_compressed         | error                                       |
// | binary data shorter than POINTS records                    | error "data ends early (...)"              |
// | compressed block: sizes inconsistent, corrupt LZF stream   | error                                       |
// | ascii: too few lines, wrong value count, unparsable value  | error "point <i> (line <l>): ..."          |
// | non-finite x, y or z (an organized cloud's empty pixel)    | point dropped, counted in a warning        |
// | every point dropped                                        | error "no point with finite coordinates"   |
// | zero-length or non-finite normal                           | warning (count); set to (0,0,0), re-estimated |
// | rgb/rgba field not 4 bytes                                 | warning; colors ignored                    |
// | bytes after the data, other than zero padding              | warning; ignored                           |
// | other fields (curvature, intensity, padding, descriptors)  | skipped silently                           |

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <vector>

#include "fas/data/color.h"
#include "fas/formats/io.h"
#include "fas/formats/pcd.h"

namespace fas {
namespace {

enum class Encoding : uint8_t { kAscii, kBinary, kCompressed };

struct Field {
  std::string name;
  char type = 'F';      // I (signed), U (unsigned), F (float)
  uint32_t size = 4;    // bytes per element
  uint32_t count = 1;   // elements per point
  uint64_t offset = 0;  // bytes from the start of a point record (binary) / of a point's values
};

struct Header {
  std::vector<Field> fields;
  uint64_t width = 0, height = 0, points = 0;
  bool has_width = false, has_height = false, has_points = false;
  float viewpoint[7] = {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f};  // tx ty tz qw qx qy qz
  Encoding encoding = Encoding::kAscii;
  uint64_t record_bytes = 0;  // sum of size x count
  uint64_t values = 0;        // sum of count (ascii values per line)
  size_t data_offset = 0;
};

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::vector<std::string_view> splitTokens(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !isSpace(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

template <typename T>
bool parseNumber(std::string_view s, T& value) {
  const char* end = s.data() + s.size();
  const char* p = s.data();
  if constexpr (std::is_floating_point_v<T>) {
    if (p != end && *p == '+') ++p;  // from_chars rejects a leading '+'
  }
  const auto r = std::from_chars(p, end, value);
  return r.ec == std::errc() && r.ptr == end;
}

bool parseHeader(const uint8_t* data, size_t size, const std::string& name, Header& h, std::string& error) {
  const size_t limit = std::min(size, kPcdMaxHeaderBytes);
  size_t pos = 0;
  uint64_t line_no = 0;
  bool has_fields = false, has_size = false, has_type = false, has_count = false, has_data = false;
  auto fail = [&](const std::string& what) {
    error = name + ": header line " + std::to_string(line_no) + ": " + what;
    return false;
  };
  while (!has_data) {
    if (pos >= limit) {
      error = name + (size > kPcdMaxHeaderBytes
                          ? ": header longer than " + std::to_string(kPcdMaxHeaderBytes) + " bytes (no DATA line within the limit)"
                          : std::string(": header has no DATA line"));
      return false;
    }
    const uint8_t* nl = static_cast<const uint8_t*>(std::memchr(data + pos, '\n', limit - pos));
    const size_t end = nl ? size_t(nl - data) : limit;
    if (!nl && limit < size) {
      error = name + ": header longer than " + std::to_string(kPcdMaxHeaderBytes) + " bytes (no DATA line within the limit)";
      return false;
    }
    const std::string_view line(reinterpret_cast<const char*>(data + pos), end - pos);
    pos = nl ? end + 1 : end;
    ++line_no;
    const std::vector<std::string_view> t = splitTokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string_view key = t[0];
    const size_t n = t.size() - 1;
    if (key == "VERSION") continue;  // 0.5-0.7 read alike; the fields below say what is there
    if (key == "FIELDS" || key == "COLUMNS") {
      if (has_fields) return fail("second FIELDS line");
      if (n == 0) return fail("FIELDS lists no field");
      has_fields = true;
      h.fields.resize(n);
      for (size_t i = 0; i < n; ++i) {
        h.fields[i].name = std::string(t[i + 1]);
        for (size_t j = 0; j < i; ++j)
          if (h.fields[j].name == h.fields[i].name && h.fields[i].name != "_")
            return fail("duplicate field '" + h.fields[i].name + "'");
      }
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (!has_fields) return fail(std::string(key) + " before FIELDS");
      bool& seen = key == "SIZE" ? has_size : key == "TYPE" ? has_type : has_count;
      if (seen) return fail("second " + std::string(key) + " line");
      seen = true;
      if (n != h.fields.size())
        return fail(std::string(key) + " has " + std::to_string(n) + " values for " + std::to_string(h.fields.size()) +
                    " fields");
      for (size_t i = 0; i < n; ++i) {
        Field& f = h.fields[i];
        const std::string_view v = t[i + 1];
        if (key == "TYPE") {
          if (v.size() != 1 || (v[0] != 'I' && v[0] != 'U' && v[0] != 'F'))
            return fail("field '" + f.name + "': TYPE '" + std::string(v) + "' is not I, U or F");
          f.type = v[0];
        } else {
          uint32_t x = 0;
          if (!parseNumber(v, x) || x == 0)
            return fail("field '" + f.name + "': invalid " + std::string(key) + " '" + std::string(v) + "'");
          (key == "SIZE" ? f.size : f.count) = x;
        }
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      uint64_t x = 0;
      if (n != 1 || !parseNumber(t[1], x)) return fail("invalid " + std::string(key) + " line");
      if (key == "WIDTH") h.width = x, h.has_width = true;
      else if (key == "HEIGHT") h.height = x, h.has_height = true;
      else h.points = x, h.has_points = true;
    } else if (key == "VIEWPOINT") {
      if (n != 7) return fail("VIEWPOINT needs 7 values (tx ty tz qw qx qy qz), got " + std::to_string(n));
      for (int i = 0; i < 7; ++i)
        if (!parseNumber(t[size_t(i) + 1], h.viewpoint[i]) || !std::isfinite(h.viewpoint[i]))
          return fail("invalid VIEWPOINT value '" + std::string(t[size_t(i) + 1]) + "'");
    } else if (key == "DATA") {
      if (n != 1) return fail("invalid DATA line");
      if (t[1] == "ascii") h.encoding = Encoding::kAscii;
      else if (t[1] == "binary") h.encoding = Encoding::kBinary;
      else if (t[1] == "binary_compressed") h.encoding = Encoding::kCompressed;
      else return fail("unknown DATA '" + std::string(t[1]) + "' (expected ascii, binary or binary_compressed)");
      has_data = true;
    } else {
      return fail("unknown keyword '" + std::string(key) + "'");
    }
  }
  h.data_offset = pos;
  if (!has_fields) {
    error = name + ": header has no FIELDS line";
    return false;
  }
  // PCD 0.5 files may omit SIZE and TYPE: every field is then a 4-byte float.
  for (Field& f : h.fields) {
    const bool valid = f.type == 'F' ? (f.size == 4 || f.size == 8)
                                     : (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!valid) {
      error = name + ": field '" + f.name + "': TYPE " + f.type + " with SIZE " + std::to_string(f.size) +
              " is not a PCD type";
      return false;
    }
    if (!has_type && f.size != 4) {
      error = name + ": field '" + f.name + "' has SIZE " + std::to_string(f.size) + " but the header has no TYPE line";
      return false;
    }
    f.offset = h.record_bytes;
    h.record_bytes += uint64_t(f.size) * f.count;
    h.values += f.count;
  }
  // PCL's rules: without WIDTH and HEIGHT the cloud is POINTS wide and 1 high.
  if (!h.has_width) {
    if (h.has_height) {
      error = name + ": HEIGHT given but no WIDTH";
      return false;
    }
    h.width = h.points;
  }
  if (!h.has_height) h.height = 1;
  if (h.width != 0 && h.height > std::numeric_limits<uint64_t>::max() / h.width) {
    error = name + ": WIDTH x HEIGHT overflows";
    return false;
  }
  if (!h.has_points) h.points = h.width * h.height;
  if (h.width * h.height != h.points) {
    error = name + ": WIDTH x HEIGHT (" + std::to_string(h.width) + " x " + std::to_string(h.height) +
            ") is not POINTS (" + std::to_string(h.points) + ")";
    return false;
  }
  if (h.points == 0) {
    error = name + ": no points (POINTS 0)";
    return false;
  }
  if (h.points > std::numeric_limits<uint32_t>::max()) {
    error = name + ": too many points (" + std::to_string(h.points) + "; at most 4294967295)";
    return false;
  }
  return true;
}

int findField(const Header& h, std::string_view a, std::string_view b = {}) {
  for (size_t i = 0; i < h.fields.size(); ++i)
    if (h.fields[i].name == a || (!b.empty() && h.fields[i].name == b)) return int(i);
  return -1;
}

// One element of a binary field as a double (coordinates and normals).
double loadValue(const uint8_t* p, const Field& f) {
  switch (f.type) {
    case 'F':
      if (f.size == 4) {
        float v;
        std::memcpy(&v, p, 4);
        return v;
      } else {
        double v;
        std::memcpy(&v, p, 8);
        return v;
      }
    case 'I': {
      int64_t v = 0;
      if (f.size == 1) v = int8_t(p[0]);
      else if (f.size == 2) { int16_t x; std::memcpy(&x, p, 2); v = x; }
      else if (f.size == 4) { int32_t x; std::memcpy(&x, p, 4); v = x; }
      else std::memcpy(&v, p, 8);
      return double(v);
    }
    default: {
      uint64_t v = 0;
      if (f.size == 1) v = p[0];
      else if (f.size == 2) { uint16_t x; std::memcpy(&x, p, 2); v = x; }
      else if (f.size == 4) { uint32_t x; std::memcpy(&x, p, 4); v = x; }
      else std::memcpy(&v, p, 8);
      return double(v);
    }
  }
}

// An ASCII value. A packed color: newer PCL prints an F rgb field as the integer of its bits
// (several opaque colors are NaN as floats), older PCL as the float; both give the same bits.
bool parseAscii(std::string_view s, const Field& f, bool packed_color, double& value, uint32_t& bits) {
  if (packed_color) {
    uint32_t u = 0;
    if (parseNumber(s, u)) {
      bits = u;
      return true;
    }
    if (f.type == 'F') {
      float v = 0.f;
      if (!parseNumber(s, v)) return false;
      std::memcpy(&bits, &v, 4);
      return true;
    }
    int32_t i = 0;
    if (!parseNumber(s, i)) return false;
    bits = uint32_t(i);
    return true;
  }
  if (f.type == 'F') return parseNumber(s, value);
  if (f.type == 'I') {
    int64_t v = 0;
    if (!parseNumber(s, v)) return false;
    value = double(v);
    return true;
  }
  uint64_t v = 0;
  if (!parseNumber(s, v)) return false;
  value = double(v);
  return true;
}

// Everything after the header; may leave `model` partly filled on failure (the caller clears it).
bool readBody(const uint8_t* data, size_t size, const std::string& name, InputModel& model, ReadReport& report,
              std::string& error, PcdReadStats* stats) {
  Header h;
  if (!parseHeader(data, size, name, h, error)) return false;
  if (stats) *stats = PcdReadStats{}, stats->width = h.width, stats->height = h.height;

  const int axis[3] = {findField(h, "x"), findField(h, "y"), findField(h, "z")};
  for (int c = 0; c < 3; ++c)
    if (axis[c] < 0) {
      error = name + ": no '" + std::string(1, char('x' + c)) + "' field";
      return false;
    }
  const int normal[3] = {findField(h, "normal_x", "nx"), findField(h, "normal_y", "ny"), findField(h, "normal_z", "nz")};
  const bool has_normal = normal[0] >= 0 && normal[1] >= 0 && normal[2] >= 0;
  if (!has_normal && (normal[0] >= 0 || normal[1] >= 0 || normal[2] >= 0))
    report.warnings.push_back("incomplete normal fields ignored");
  int color = findField(h, "rgb", "rgba");
  if (color >= 0 && h.fields[size_t(color)].size != 4) {
    report.warnings.push_back("color field '" + h.fields[size_t(color)].name + "' is not 4 bytes: colors ignored");
    color = -1;
  }

  const uint64_t n = h.points;
  const uint8_t* body = data + h.data_offset;
  const size_t body_size = size - h.data_offset;
  std::vector<uint8_t> unpacked;  // binary_compressed: the fields one after another
  size_t used = 0;                // bytes of the body the data occupies
  if (h.encoding == Encoding::kBinary) {
    if (h.record_bytes != 0 && n > body_size / h.record_bytes) {
      error = name + ": data ends early (" + std::to_string(body_size / h.record_bytes) + " of " + std::to_string(n) +
              " points of " + std::to_string(h.record_bytes) + " bytes present)";
      return false;
    }
    used = size_t(n * h.record_bytes);
  } else if (h.encoding == Encoding::kCompressed) {
    if (body_size < 8) {
      error = name + ": binary_compressed data ends before its sizes";
      return false;
    }
    uint32_t packed = 0, unpacked_size = 0;
    std::memcpy(&packed, body, 4);
    std::memcpy(&unpacked_size, body + 4, 4);
    if (packed > body_size - 8) {
      error = name + ": compressed block of " + std::to_string(packed) + " bytes runs past the end of the file (" +
              std::to_string(body_size - 8) + " bytes left)";
      return false;
    }
    // The sizes field is 32 bits: more than 4 GiB of points cannot be one block (and n x record
    // must not wrap around).
    const bool fits = n <= std::numeric_limits<uint32_t>::max() / h.record_bytes;
    if (!fits || uint64_t(unpacked_size) != n * h.record_bytes) {
      error = name + ": compressed block unpacks to " + std::to_string(unpacked_size) + " bytes, but " +
              std::to_string(n) + " points of " + std::to_string(h.record_bytes) + " bytes need " +
              (fits ? std::to_string(n * h.record_bytes) : std::string("more than 4 GiB"));
      return false;
    }
    // LZF turns 3 bytes into at most 264: a larger claim is corrupt, and is refused before allocating.
    if (uint64_t(unpacked_size) > 88 * uint64_t(packed)) {
      error = name + ": compressed block of " + std::to_string(packed) + " bytes cannot unpack to " +
              std::to_string(unpacked_size);
      return false;
    }
    unpacked.resize(unpacked_size);
    if (!lzfDecompress(body + 8, packed, unpacked.data(), unpacked.size())) {
      error = name + ": corrupt binary_compressed data (the LZF stream does not unpack to " +
              std::to_string(unpacked_size) + " bytes)";
      return false;
    }
    used = 8 + size_t(packed);
  } else if (n > body_size / (2 * std::max<uint64_t>(h.values, 1))) {
    // ASCII: every value takes at least two bytes (a digit and a separator).
    error = name + ": POINTS " + std::to_string(n) + " with " + std::to_string(h.values) + " values each, but only " +
            std::to_string(body_size) + " bytes of data remain";
    return false;
  }

  // Where element 0 of field f of point i lies (binary encodings).
  auto at = [&](uint64_t i, int f) -> const uint8_t* {
    const Field& fd = h.fields[size_t(f)];
    if (h.encoding == Encoding::kBinary) return body + i * h.record_bytes + fd.offset;
    return unpacked.data() + n * fd.offset + i * uint64_t(fd.size) * fd.count;
  };

  model.positions.reserve(size_t(3 * n));
  if (has_normal) model.normals.reserve(size_t(3 * n));
  if (color >= 0) model.colors.reserve(size_t(3 * n));
  uint64_t dropped = 0, zeroed = 0;
  auto add = [&](const double p[3], const double nrm[3], uint32_t rgb) {
    const float x = float(p[0]), y = float(p[1]), z = float(p[2]);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      ++dropped;
      return;
    }
    model.positions.insert(model.positions.end(), {x, y, z});
    if (has_normal) {
      float v[3] = {float(nrm[0]), float(nrm[1]), float(nrm[2])};
      const bool ok = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) &&
                      (v[0] != 0.f || v[1] != 0.f || v[2] != 0.f);
      if (!ok) v[0] = v[1] = v[2] = 0.f, ++zeroed;
      model.normals.insert(model.normals.end(), {v[0], v[1], v[2]});
    }
    if (color >= 0)
      model.colors.insert(model.colors.end(), {srgbByteToLinear(uint8_t(rgb >> 16)), srgbByteToLinear(uint8_t(rgb >> 8)),
                                               srgbByteToLinear(uint8_t(rgb))});
  };

  if (h.encoding != Encoding::kAscii) {
    for (uint64_t i = 0; i < n; ++i) {
      double p[3], nrm[3] = {0, 0, 0};
      uint32_t rgb = 0;
      for (int c = 0; c < 3; ++c) p[c] = loadValue(at(i, axis[c]), h.fields[size_t(axis[c])]);
      if (has_normal)
        for (int c = 0; c < 3; ++c) nrm[c] = loadValue(at(i, normal[c]), h.fields[size_t(normal[c])]);
      if (color >= 0) std::memcpy(&rgb, at(i, color), 4);
      add(p, nrm, rgb);
    }
  } else {
    // The value index of element 0 of each field on a line.
    std::vector<uint64_t> first(h.fields.size());
    for (size_t f = 0, v = 0; f < h.fields.size(); v += h.fields[f].count, ++f) first[f] = v;
    std::vector<std::string_view> tokens;
    size_t pos = 0;
    uint64_t line_no = 0;
    for (uint64_t i = 0; i < n;) {
      if (pos >= body_size) {
        error = name + ": file ends early (" + std::to_string(i) + " of " + std::to_string(n) + " points present)";
        return false;
      }
      const uint8_t* nl = static_cast<const uint8_t*>(std::memchr(body + pos, '\n', body_size - pos));
      const size_t end = nl ? size_t(nl - body) : body_size;
      const std::string_view line(reinterpret_cast<const char*>(body + pos), end - pos);
      pos = nl ? end + 1 : end;
      ++line_no;
      tokens = splitTokens(line);
      if (tokens.empty()) continue;
      const std::string where = " (data line " + std::to_string(line_no) + ")";
      if (tokens.size() != h.values) {
        error = name + ": point " + std::to_string(i) + where + ": " + std::to_string(tokens.size()) +
                " values, the header declares " + std::to_string(h.values);
        return false;
      }
      double p[3], nrm[3] = {0, 0, 0};
      uint32_t rgb = 0, unused_bits = 0;
      auto value = [&](int f, bool packed, double& out, uint32_t& bits) {
        const std::string_view s = tokens[size_t(first[size_t(f)])];
        if (parseAscii(s, h.fields[size_t(f)], packed, out, bits)) return true;
        error = name + ": point " + std::to_string(i) + where + ": invalid value '" + std::string(s) + "' for field '" +
                h.fields[size_t(f)].name + "'";
        return false;
      };
      for (int c = 0; c < 3; ++c)
        if (!value(axis[c], false, p[c], unused_bits)) return false;
      if (has_normal)
        for (int c = 0; c < 3; ++c)
          if (!value(normal[c], false, nrm[c], unused_bits)) return false;
      double unused = 0;
      if (color >= 0 && !value(color, true, unused, rgb)) return false;
      add(p, nrm, rgb);
      ++i;
    }
    used = pos;
    while (used < body_size && (isSpace(char(body[used])) || body[used] == '\n')) ++used;
  }

  if (model.positions.empty()) {
    error = name + ": no point with finite coordinates (all " + std::to_string(n) + " are NaN or infinite)";
    return false;
  }
  report.format = h.encoding == Encoding::kAscii    ? "pcd-ascii"
                  : h.encoding == Encoding::kBinary ? "pcd-binary"
                                                    : "pcd-binary-compressed";
  report.vertices = n;
  report.attributes.push_back("position");
  if (has_normal) report.attributes.push_back("normal");
  if (color >= 0) report.attributes.push_back("color");
  if (dropped > 0)
    report.warnings.push_back(std::to_string(dropped) + " of " + std::to_string(n) +
                              " points with a non-finite coordinate dropped" +
                              (h.height > 1 ? " (pixels without depth in the organized " + std::to_string(h.width) +
                                                  " x " + std::to_string(h.height) + " cloud)"
                                            : std::string()));
  if (zeroed > 0)
    report.warnings.push_back(std::to_string(zeroed) +
                              " zero-length or non-finite normals set to (0, 0, 0) for re-estimation");
  // PCL pads a binary_compressed file with zero bytes (it sizes the file before compressing).
  if (std::any_of(body + used, body + body_size, [](uint8_t b) { return b != 0; }))
    report.warnings.push_back(std::to_string(body_size - used) + " bytes after the last point ignored");

  // An organized cloud is one sensor image; an explicit pose says where the sensor was. The
  // default pose of an unorganized cloud says nothing (PCL writes it for every cloud).
  static constexpr float kDefaultPose[7] = {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f};
  const bool explicit_pose = !std::equal(h.viewpoint, h.viewpoint + 7, kDefaultPose);
  if (h.height > 1 || explicit_pose) {
    model.has_viewpoint = true;
    for (int c = 0; c < 3; ++c) model.viewpoint[c] = h.viewpoint[c];
  }
  if (stats) stats->points_dropped = dropped, stats->normals_zeroed = zeroed;
  return true;
}

}  // namespace

bool lzfDecompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  size_t ip = 0, op = 0;
  while (ip < in_size) {
    const uint32_t ctrl = in[ip++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const size_t len = ctrl + 1;
      if (len > in_size - ip || len > out_size - op) return false;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    // A back reference: length (ctrl >> 5) + 2, or 7 + next byte + 2; distance from the low bits.
    size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_size) return false;
      len += in[ip++];
    }
    len += 2;
    if (ip >= in_size) return false;
    const size_t back = ((size_t(ctrl) & 0x1f) << 8) + in[ip++] + 1;
    if (back > op || len > out_size - op) return false;
    for (size_t i = 0; i < len; ++i, ++op) out[op] = out[op - back];  // may overlap: byte by byte
  }
  return op == out_size;
}

bool readPcdFromMemory(const uint8_t* data, size_t size, const std::string& name, InputModel& model,
                       ReadReport& report, std::string& error, PcdReadStats* stats) {
  model = InputModel{};
  if (readBody(data, size, name, model, report, error, stats)) return true;
  model = InputModel{};  // an ASCII error can come after some points were read
  return false;
}

bool readPcd(const std::string& path, InputModel& model, ReadReport& report, std::string& error, PcdReadStats* stats) {
  model = InputModel{};
  report = ReadReport{};
  std::vector<uint8_t> bytes;
  if (!readModelFileBytes(path, bytes, error)) return false;
  report.file_bytes = bytes.size();
  return readPcdFromMemory(bytes.data(), bytes.size(), path, model, report, error, stats);
}

}  // namespace fas

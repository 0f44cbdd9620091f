// Wavefront OBJ input (tinyobjloader) with UVs, vertex colors and a base color texture. See
// docs/inputs.md "OBJ" for the conventions (UV origin, color encoding, texture lookup).
//
// tinyobjloader only warns about face indices out of range, and its polygon triangulation reads
// the vertices such indices name, so this file first scans the text itself: every number of a
// v / vt / vn line must be finite, and every face index must name an existing element. Only then
// are the bytes handed to tinyobjloader for parsing, .mtl reading and triangulation.
#include "fas/formats/obj.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>

#include "fas/data/color.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"

namespace fas {
namespace {

struct ScanResult {
  uint64_t v = 0, vt = 0, vn = 0, faces = 0, short_faces = 0;
  std::vector<std::string> mtllibs;
};

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view nextToken(std::string_view& line) {
  size_t b = 0;
  while (b < line.size() && isSpace(line[b])) ++b;
  size_t e = b;
  while (e < line.size() && !isSpace(line[e])) ++e;
  const std::string_view token = line.substr(b, e - b);
  line.remove_prefix(e);
  return token;
}

bool parseDouble(std::string_view token, double& value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}

bool parseInt(std::string_view token, long long& value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && end == token.data() + token.size();
}

// The lines of a text, numbered from 1, without their '\n'.
class LineCursor {
 public:
  explicit LineCursor(const std::string& text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    if (end == std::string::npos) end = text_.size();
    line = std::string_view(text_.data() + pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  size_t number() const { return number_; }

 private:
  const std::string& text_;
  size_t pos_ = 0, number_ = 0;
};

// Throws nothing; returns "" or the problem of the first bad line.
std::string scanObj(const std::string& text, ScanResult& scan) {
  LineCursor lines(text);
  std::string_view line;
  // Largest positive index per kind, with its line, checked against the totals at the end
  // (OBJ allows a face to name a vertex defined further down).
  long long max_index[3] = {0, 0, 0};
  size_t max_line[3] = {0, 0, 0};
  const char* kind_name[3] = {"vertex", "texture coordinate", "normal"};
  while (lines.next(line)) {
    const size_t line_no = lines.number();
    const std::string at = "line " + std::to_string(line_no) + ": ";
    const std::string_view key = nextToken(line);
    if (key.empty() || key[0] == '#') continue;
    if (key == "v" || key == "vt" || key == "vn") {
      const size_t min_count = key == "vt" ? 1 : 3;
      size_t count = 0;
      for (std::string_view tok = nextToken(line); !tok.empty() && tok[0] != '#'; tok = nextToken(line)) {
        double value;
        if (!parseDouble(tok, value))
          return at + "cannot read '" + std::string(tok) + "' as a number in a '" + std::string(key) + "' line";
        if (!std::isfinite(value) || std::fabs(value) > double(FLT_MAX))
          return at + "'" + std::string(key) + "' has a non-finite value (" + std::string(tok) + ")";
        ++count;
      }
      if (count < min_count)
        return at + "'" + std::string(key) + "' line has " + std::to_string(count) + " number(s), expected at least " +
               std::to_string(min_count);
      (key == "v" ? scan.v : key == "vt" ? scan.vt : scan.vn) += 1;
    } else if (key == "f") {
      const uint64_t current[3] = {scan.v, scan.vt, scan.vn};
      size_t corners = 0;
      for (std::string_view tok = nextToken(line); !tok.empty() && tok[0] != '#'; tok = nextToken(line)) {
        ++corners;
        for (int kind = 0; kind < 3 && !tok.empty(); ++kind) {
          const size_t slash = tok.find('/');
          const std::string_view part = tok.substr(0, slash);
          tok = slash == std::string_view::npos ? std::string_view() : tok.substr(slash + 1);
          if (part.empty()) {
            if (kind == 0) return at + "face corner without a vertex index";
            continue;
          }
          long long index;
          if (!parseInt(part, index)) return at + "cannot read face index '" + std::string(part) + "'";
          if (index == 0) return at + "face index 0 is invalid (OBJ indices start at 1)";
          if (index < 0) {
            // Relative to the elements defined so far.
            if (uint64_t(-index) > current[kind])
              return at + "face refers to " + kind_name[kind] + " " + std::to_string(index) + ", but only " +
                     std::to_string(current[kind]) + " are defined before it";
          } else if (index > max_index[kind]) {
            max_index[kind] = index;
            max_line[kind] = line_no;
          }
        }
      }
      ++scan.faces;
      if (corners < 3) ++scan.short_faces;
    } else if (key == "mtllib") {
      const std::string_view name = nextToken(line);
      if (!name.empty()) scan.mtllibs.emplace_back(name);
    }
  }
  const uint64_t totals[3] = {scan.v, scan.vt, scan.vn};
  for (int kind = 0; kind < 3; ++kind)
    if (uint64_t(max_index[kind]) > totals[kind])
      return "line " + std::to_string(max_line[kind]) + ": face refers to " + kind_name[kind] + " " +
             std::to_string(max_index[kind]) + ", but the file has " + std::to_string(totals[kind]);
  return "";
}

// The line number of the index-th (0-based) element of `key` ("v", "vt" or "vn"); 0 if absent.
size_t lineOfElement(const std::string& text, std::string_view key, size_t index) {
  LineCursor lines(text);
  std::string_view line;
  size_t seen = 0;
  while (lines.next(line))
    if (nextToken(line) == key && seen++ == index) return lines.number();
  return 0;
}

// tinyobjloader parses numbers itself, and not always as std::from_chars does in the scan:
// fuzzing found "0e3992423", which is 0 but which it reads as 0 * 10^3992423 = NaN. So its
// results are checked too. Returns "" or the problem, naming the line.
std::string checkParsedFinite(const std::string& text, const tinyobj::attrib_t& attrib) {
  struct Array {
    const std::vector<tinyobj::real_t>& values;
    size_t per_element;
    const char* key;
  };
  const Array arrays[] = {{attrib.vertices, 3, "v"}, {attrib.colors, 3, "v"}, {attrib.texcoords, 2, "vt"},
                          {attrib.normals, 3, "vn"}};
  for (const Array& a : arrays)
    for (size_t k = 0; k < a.values.size(); ++k)
      if (!std::isfinite(a.values[k]))
        return "line " + std::to_string(lineOfElement(text, a.key, k / a.per_element)) + ": '" + a.key +
               "' line reads as a non-finite value (a number with an exponent out of range?)";
  return "";
}

std::string dirOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string joinPath(const std::string& dir, std::string name) {
  std::replace(name.begin(), name.end(), '\\', '/');  // .mtl files written on Windows
  if (!name.empty() && name[0] == '/') return name;
  return dir + "/" + name;
}

// Reads .mtl files relative to the .obj's folder (tinyobjloader's own reader splits its search
// path on ':'), and remembers which file it read so map_Kd resolves relative to it.
class MtlReader : public tinyobj::MaterialReader {
 public:
  explicit MtlReader(std::string dir) : dir_(std::move(dir)) {}
  bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials,
                  std::map<std::string, int>* names, std::string* warn, std::string* err) override {
    const std::string path = joinPath(dir_, name);
    // Through readFileBytes, which takes regular files only: fuzzing found that an ifstream on
    // "mtllib /dev/zero" (or a FIFO) made tinyobjloader read one endless line, until out of memory.
    std::vector<uint8_t> bytes;
    std::string read_error;
    if (!readFileBytes(path, bytes, read_error)) {
      if (warn) *warn += "material file '" + name + "' not found (or not a regular file)\n";
      return false;
    }
    std::istringstream in(std::string(bytes.begin(), bytes.end()));
    tinyobj::LoadMtl(names, materials, &in, warn, err);
    if (loaded_.empty()) loaded_ = path;
    return true;
  }
  const std::string& loaded() const { return loaded_; }

 private:
  std::string dir_;
  std::string loaded_;
};

// Unwelds corners into one output vertex per distinct (v, vt, vn): chains per position index in
// flat arrays, so the result depends on the corner order only.
class Unwelder {
 public:
  explicit Unwelder(size_t positions) : head_(positions, -1) {}
  uint32_t vertex(int v, int vt, int vn) {
    for (int32_t e = head_[size_t(v)]; e >= 0; e = entries_[size_t(e)].next)
      if (entries_[size_t(e)].vt == vt && entries_[size_t(e)].vn == vn) return entries_[size_t(e)].out;
    const uint32_t out = uint32_t(keys_.size());
    entries_.push_back({vt, vn, out, head_[size_t(v)]});
    head_[size_t(v)] = int32_t(entries_.size() - 1);
    keys_.push_back({v, vt, vn});
    return out;
  }
  struct Key {
    int v, vt, vn;
  };
  const std::vector<Key>& keys() const { return keys_; }

 private:
  struct Entry {
    int vt, vn;
    uint32_t out;
    int32_t next;
  };
  std::vector<int32_t> head_;
  std::vector<Entry> entries_;
  std::vector<Key> keys_;
};

}  // namespace

bool readObj(const std::string& path, const std::string& texture_path, InputModel& model,
             ReadReport& report, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) {
    model = InputModel{};
    report = ReadReport{};
    return false;
  }
  return readObjFromMemory(bytes.data(), bytes.size(), path, texture_path, model, report, error);
}

bool readObjFromMemory(const uint8_t* data, size_t size, const std::string& path,
                       const std::string& texture_path, InputModel& model, ReadReport& report,
                       std::string& error) {
  model = InputModel{};
  report = ReadReport{};
  report.format = "obj";
  report.file_bytes = size;
  auto failWith = [&](const std::string& problem) {
    error = path + ": " + problem;
    model = InputModel{};
    return false;
  };
  try {
    if (size == 0) return failWith("file is empty (0 bytes)");
    std::string text(reinterpret_cast<const char*>(data), size);
    // A UTF-8 byte order mark (Windows editors) would hide the first line's keyword.
    if (text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);

    ScanResult scan;
    if (std::string problem = scanObj(text, scan); !problem.empty()) return failWith(problem);
    if (scan.v == 0) return failWith("no vertices ('v' lines): not an OBJ model");
    if (scan.v > 0x7fffffffull || scan.vt > 0x7fffffffull || scan.vn > 0x7fffffffull)
      return failWith("more than 2^31 elements of one kind");
    report.vertices = scan.v;
    report.faces = scan.faces;

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::istringstream stream(text);
    MtlReader mtl_reader(dirOf(path));
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &stream, &mtl_reader,
                          /*triangulate=*/true, /*default_vcols_fallback=*/false)) {
      std::string line = err.substr(0, err.find('\n'));
      return failWith("OBJ parse error: " + (line.empty() ? std::string("unknown") : line));
    }
    for (size_t b = 0; b < warn.size();) {
      size_t e = warn.find('\n', b);
      if (e == std::string::npos) e = warn.size();
      std::string line = warn.substr(b, e - b);
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '.')) line.pop_back();
      // Degenerate faces are counted below; "Degenerated face found" would repeat per face.
      if (!line.empty() && line.find("Degenerated face") == std::string::npos) report.warnings.push_back(line);
      b = e + 1;
    }
    if (scan.short_faces > 0)
      report.warnings.push_back("skipped " + std::to_string(scan.short_faces) + " face(s) with fewer than 3 vertices");
    const size_t nv = attrib.vertices.size() / 3;
    const size_t nvt = attrib.texcoords.size() / 2;
    const size_t nvn = attrib.normals.size() / 3;
    if (nv != scan.v) return failWith("OBJ parse error: read " + std::to_string(nv) + " vertices, counted " + std::to_string(scan.v));
    if (std::string problem = checkParsedFinite(text, attrib); !problem.empty()) return failWith(problem);

    // Materials and texture.
    std::vector<int32_t> material_map(materials.size() + 1, -1);  // tinyobj id + 1 -> model material
    std::vector<int32_t> image_of_material(materials.size(), -1);
    bool override_texture = !texture_path.empty();
    if (override_texture) {
      Image image;
      std::string image_error;
      if (!readImage(texture_path, image, image_error)) return failWith("texture " + image_error);
      model.images.push_back(std::move(image));
      model.materials.push_back(Material{});
      model.materials[0].base_color_image = 0;
      for (const tinyobj::material_t& m : materials)
        if (!m.diffuse_texname.empty()) {
          report.warnings.push_back("the given texture overrides the .mtl's map_Kd ('" + m.diffuse_texname + "')");
          break;
        }
    }
    const std::string mtl_dir = mtl_reader.loaded().empty() ? dirOf(path) : dirOf(mtl_reader.loaded());
    auto modelMaterial = [&](int id) -> int32_t {
      if (override_texture) return 0;
      if (id < -1 || id >= int(materials.size())) id = -1;
      int32_t& slot = material_map[size_t(id + 1)];
      if (slot >= 0) return slot;
      Material m;
      if (id >= 0) {
        const tinyobj::material_t& src = materials[size_t(id)];
        if (!src.diffuse_texname.empty()) {
          // Textured: the texture alone is the base color (Kd is commonly a placeholder then).
          const std::string image_path = joinPath(mtl_dir, src.diffuse_texname);
          Image image;
          std::string image_error;
          if (!readImage(image_path, image, image_error))
            throw std::runtime_error("texture '" + src.diffuse_texname + "' (map_Kd of material '" + src.name +
                                     "'): " + image_error);
          m.base_color_image = int32_t(model.images.size());
          model.images.push_back(std::move(image));
        } else {
          // Kd as a linear color, as Blender's and glTF converters' importers take it.
          for (int c = 0; c < 3; ++c) m.base_color_factor[c] = std::clamp(float(src.diffuse[c]), 0.f, 1.f);
        }
        m.base_color_factor[3] = std::clamp(float(src.dissolve), 0.f, 1.f);
      }
      slot = int32_t(model.materials.size());
      model.materials.push_back(m);
      return slot;
    };

    // Triangles (tinyobj has triangulated polygons already).
    struct Corner {
      int v, vt, vn;
    };
    std::vector<Corner> corners;
    std::vector<int32_t> corner_material;
    uint64_t dropped = 0, skipped = 0;
    bool any_vt_corner = false;
    for (const tinyobj::shape_t& shape : shapes) {
      size_t offset = 0;
      for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
        const size_t count = shape.mesh.num_face_vertices[f];
        if (offset + count > shape.mesh.indices.size()) return failWith("OBJ parse error: face indices truncated");
        if (count != 3) {
          ++skipped;
          offset += count;
          continue;
        }
        Corner c[3];
        for (int k = 0; k < 3; ++k) {
          const tinyobj::index_t& idx = shape.mesh.indices[offset + size_t(k)];
          // Checked by the scan already; kept as a guard against a reader change.
          if (idx.vertex_index < 0 || size_t(idx.vertex_index) >= nv || idx.texcoord_index >= int(nvt) ||
              idx.normal_index >= int(nvn))
            return failWith("face index out of range in shape '" + shape.name + "'");
          c[k] = {idx.vertex_index, idx.texcoord_index, idx.normal_index};
          any_vt_corner |= idx.texcoord_index >= 0;
        }
        offset += 3;
        if (c[0].v == c[1].v || c[1].v == c[2].v || c[0].v == c[2].v) {
          ++dropped;
          continue;
        }
        const int mat = f < shape.mesh.material_ids.size() ? shape.mesh.material_ids[f] : -1;
        const int32_t material = (override_texture || !materials.empty()) ? modelMaterial(mat) : -1;
        for (const Corner& k : c) corners.push_back(k);
        corner_material.push_back(material);
      }
    }
    if (skipped > 0) report.warnings.push_back("skipped " + std::to_string(skipped) + " face(s) tinyobjloader did not triangulate");
    if (dropped > 0) report.warnings.push_back("dropped " + std::to_string(dropped) + " degenerate triangle(s) (a repeated vertex)");
    const bool textured = !model.images.empty();
    if (!textured && any_vt_corner)
      report.warnings.push_back("the file has UVs (vt) but no texture (no map_Kd in a .mtl and none given): UVs unused");
    if (textured && !any_vt_corner) return failWith("a texture is given but no face has UVs (vt)");

    // Vertex colors: the "v x y z r g b" extension, written by scanners and MeshLab as the
    // display colors: sRGB-encoded in [0, 1] (or 0..255 by some writers).
    std::vector<float> colors;
    if (attrib.colors.size() == 3 * nv) {
      float max_value = 0.f;
      for (float c : attrib.colors) max_value = std::max(max_value, c);
      const float scale = max_value > 1.f ? 1.f / 255.f : 1.f;
      if (max_value > 1.f) report.warnings.push_back("vertex colors exceed 1: read as 0..255 values");
      colors.resize(attrib.colors.size());
      for (size_t k = 0; k < colors.size(); ++k)
        colors[k] = srgbToLinear(std::clamp(attrib.colors[k] * scale, 0.f, 1.f));
    }

    report.attributes.push_back("position");
    if (corners.empty()) {
      // No face: a point set (v lines, with vn paired by order when there is one per v).
      model.positions.assign(attrib.vertices.begin(), attrib.vertices.end());
      if (nvn == nv) model.normals.assign(attrib.normals.begin(), attrib.normals.end());
      model.colors = colors;
      model.materials.clear();
      model.images.clear();
      if (textured) report.warnings.push_back("the file has no faces: a point set, the texture is unused");
      if (!model.normals.empty()) report.attributes.push_back("normal");
      if (!model.colors.empty()) report.attributes.push_back("color");
      return true;
    }

    const bool use_normals = nvn > 0;
    uint64_t missing_uv = 0;
    if (!textured && !use_normals) {
      // Positions only: keep the file's vertex order and indices.
      model.positions.assign(attrib.vertices.begin(), attrib.vertices.end());
      model.colors = colors;
      model.triangles.reserve(corners.size());
      for (const Corner& c : corners) model.triangles.push_back(uint32_t(c.v));
    } else {
      Unwelder unwelder(nv);
      model.triangles.reserve(corners.size());
      for (const Corner& c : corners)
        model.triangles.push_back(unwelder.vertex(c.v, textured ? c.vt : -1, use_normals ? c.vn : -1));
      const auto& keys = unwelder.keys();
      model.positions.resize(3 * keys.size());
      if (use_normals) model.normals.assign(3 * keys.size(), 0.f);
      if (textured) model.uvs.resize(2 * keys.size());
      if (!colors.empty()) model.colors.resize(3 * keys.size());
      for (size_t i = 0; i < keys.size(); ++i) {
        const auto& k = keys[i];
        for (int a = 0; a < 3; ++a) model.positions[3 * i + size_t(a)] = attrib.vertices[3 * size_t(k.v) + size_t(a)];
        if (!colors.empty())
          for (int a = 0; a < 3; ++a) model.colors[3 * i + size_t(a)] = colors[3 * size_t(k.v) + size_t(a)];
        if (use_normals && k.vn >= 0)
          for (int a = 0; a < 3; ++a) model.normals[3 * i + size_t(a)] = attrib.normals[3 * size_t(k.vn) + size_t(a)];
        if (textured) {
          if (k.vt >= 0) {
            // OBJ puts the UV origin bottom-left (v up); InputModel uses glTF's top-left (v down).
            model.uvs[2 * i] = attrib.texcoords[2 * size_t(k.vt)];
            model.uvs[2 * i + 1] = 1.f - attrib.texcoords[2 * size_t(k.vt) + 1];
          } else {
            ++missing_uv;
          }
        }
      }
    }
    if (missing_uv > 0)
      report.warnings.push_back(std::to_string(missing_uv) + " textured vertex(es) have no UV (vt): set to (0, 0)");
    if (model.materials.size() > 1) {
      model.triangle_materials.reserve(corner_material.size());
      for (int32_t m : corner_material) model.triangle_materials.push_back(uint32_t(m));  // all >= 0 here
    }
    report.triangles = model.triangleCount();
    if (use_normals) report.attributes.push_back("normal");
    if (!model.colors.empty()) report.attributes.push_back("color");
    if (textured) {
      report.attributes.push_back("uv");
      report.attributes.push_back("texture");
    }
  } catch (const std::bad_alloc&) {
    return failWith("out of memory while reading");
  } catch (const std::exception& e) {
    return failWith(e.what());
  } catch (...) {
    return failWith("OBJ parse error");
  }
  return true;
}

}  // namespace fas

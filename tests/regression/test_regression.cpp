// Regression corpus replay: each file in tests/regression/ goes through the reader named in
// expected.txt, which also gives the outcome: "ok", or "error: <text>" where <text> must occur
// in the reader's one-line error (which must start with "<file>: "). Fuzzer findings land
// here (see docs/reliability.md), so a fixed bug stays fixed in the normal test suite.
#include <dirent.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "fas/formats/asset_reader.h"
#include "fas/formats/gltf_reader.h"
#include "fas/formats/io.h"
#include "fas/formats/obj.h"
#include "fas/formats/pcd.h"
#include "fas/formats/ply.h"

// The hierarchy fuzz target, compiled in with FAS_FUZZ_REPLAY (its checks throw): a .hier file
// is one input of tests/fuzz/fuzz_hierarchy.cpp, replayed through validation and selection.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

const std::string kDir = std::string(FAS_TEST_SOURCE_DIR) + "/regression";

struct Entry {
  std::string file;
  std::string reader;
  std::string expected;  // "ok" or "error: ..."
  int line = 0;
};

std::vector<Entry> readManifest() {
  std::ifstream in(kDir + "/expected.txt");
  REQUIRE(in);
  std::vector<Entry> entries;
  std::string text;
  int line_no = 0;
  while (std::getline(in, text)) {
    ++line_no;
    if (text.empty() || text[0] == '#') continue;
    std::istringstream line(text);
    Entry e;
    e.line = line_no;
    line >> e.file >> e.reader;
    std::getline(line >> std::ws, e.expected);
    INFO("expected.txt line " << line_no << ": " << text);
    REQUIRE(!e.file.empty());
    REQUIRE(!e.reader.empty());
    REQUIRE((e.expected == "ok" || e.expected.rfind("error: ", 0) == 0));
    entries.push_back(e);
  }
  return entries;
}

// Runs one reader on a file; returns whether it succeeded, with the error and model.
bool readWith(const std::string& reader, const std::string& path, fas::InputModel& model, std::string& error) {
  fas::ReadReport report;
  if (reader == "ply") return fas::readPly(path, model, report, error);
  if (reader == "pcd") return fas::readPcd(path, model, report, error);
  if (reader == "gltf") return fas::readGltf(path, model, report, error);
  if (reader == "obj") return fas::readObj(path, "", model, report, error);
  if (reader == "hierarchy") {
    // "ok" means every check of the fuzz target held; a broken one throws with its message.
    std::vector<uint8_t> bytes;
    REQUIRE(fas::readFileBytes(path, bytes, error));
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    model.positions = {0.f, 0.f, 0.f};  // stands for "replayed"
    return true;
  }
  if (reader == "asset") {
    // The baked-asset reader: success is reported as a model with the finest level's points.
    fas::ReadAsset asset;
    if (!fas::readAsset(path, asset, error)) return false;
    if (!asset.level_points.empty()) model.positions = asset.level_points[0].positions;
    return true;
  }
  FAIL("unknown reader '" << reader << "' in expected.txt");
  return false;
}

bool modelEmpty(const fas::InputModel& m) {
  return m.positions.empty() && m.normals.empty() && m.colors.empty() && m.radii.empty() && m.uvs.empty() &&
         m.triangles.empty() && m.materials.empty() && m.images.empty();
}

}  // namespace

TEST_CASE("regression corpus: every file gives the outcome expected.txt lists") {
  const std::vector<Entry> entries = readManifest();
  REQUIRE(!entries.empty());
  for (const Entry& e : entries) {
    DYNAMIC_SECTION(e.file << " through the " << e.reader << " reader gives " << e.expected) {
      const std::string path = kDir + "/" + e.file;
      fas::InputModel model;
      std::string error;
      const bool ok = readWith(e.reader, path, model, error);
      INFO("error: " << error);
      if (e.expected == "ok") {
        CHECK(ok);
        CHECK(model.vertexCount() > 0);
      } else {
        REQUIRE_FALSE(ok);
        CHECK(error.rfind(path + ": ", 0) == 0);
        CHECK(error.find('\n') == std::string::npos);
        CHECK(error.size() < path.size() + 400);  // one readable line, not a dump of the input
        CHECK(error.find(e.expected.substr(7)) != std::string::npos);
        CHECK(modelEmpty(model));
      }
    }
  }
}

TEST_CASE("regression corpus: every file in the folder is listed in expected.txt") {
  const std::vector<Entry> entries = readManifest();
  std::set<std::string> listed;
  for (const Entry& e : entries) {
    INFO("expected.txt line " << e.line << " lists " << e.file << " twice");
    CHECK(listed.insert(e.file).second);
  }
  DIR* dir = opendir(kDir.c_str());
  REQUIRE(dir);
  std::vector<std::string> unlisted;
  while (const dirent* d = readdir(dir)) {
    const std::string name = d->d_name;
    if (name == "." || name == ".." || name == "expected.txt" || name == "CMakeLists.txt" ||
        (name.size() > 4 && name.compare(name.size() - 4, 4, ".cpp") == 0) ||
        (name.size() > 6 && name.compare(name.size() - 6, 6, ".cmake") == 0))
      continue;
    if (!listed.count(name)) unlisted.push_back(name);
  }
  closedir(dir);
  std::sort(unlisted.begin(), unlisted.end());
  std::string names;
  for (const std::string& name : unlisted) names += " " + name;
  INFO("not in expected.txt:" << names);
  CHECK(unlisted.empty());
  for (const std::string& name : listed) {
    INFO("expected.txt lists a missing file: " << name);
    CHECK(std::ifstream(kDir + "/" + name).good());
  }
}

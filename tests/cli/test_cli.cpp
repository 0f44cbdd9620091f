// End-to-end tests of the fas-bake binary (its path comes from CMake as FAS_BAKE_PATH): exit
// codes and messages, real bakes read back with the asset reader and with tinygltf, the
// hierarchy reproducing every stored level, and byte-identical output across runs and threads.
#include <catch2/catch.hpp>

#include <dirent.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/data.h"
#include "common/scratch_dir.h"
#include "fas/formats/asset_reader.h"
#include "fas/formats/io.h"

namespace {

struct Result {
  int code = -1;
  std::string out, err;
};

std::string quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) {
    if (c == '\'') q.append("'\\''");
    else q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

Result runBake(const std::vector<std::string>& args, const std::string& dir) {
  std::string cmd = quote(FAS_BAKE_PATH);
  // appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on `" " + std::string`
  for (const auto& a : args) {
    cmd.push_back(' ');
    cmd.append(quote(a));
  }
  cmd.append(" >");
  cmd.append(quote(dir + "/stdout.txt"));
  cmd.append(" 2>");
  cmd.append(quote(dir + "/stderr.txt"));
  cmd.append(" </dev/null");
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(dir + "/stdout.txt");
  r.err = slurp(dir + "/stderr.txt");
  return r;
}

bool exists(const std::string& p) { return access(p.c_str(), F_OK) == 0; }

size_t lineCount(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

std::set<std::array<float, 3>> pointSet(const std::vector<float>& xyz) {
  std::set<std::array<float, 3>> s;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) s.insert({xyz[i], xyz[i + 1], xyz[i + 2]});
  return s;
}

// The cut with `count` surfels rebuilt from the hierarchy arrays alone: the live set after the
// fewest collapses k that leave `count` surfels, i.e. every node made by step <= k whose parent
// was made after step k (or is absent).
std::vector<uint32_t> cutFromArrays(const fas::rt::HierarchyView& v, uint32_t count) {
  std::vector<uint32_t> inner;
  for (uint32_t n = 0; n < v.node_count; ++n)
    if (v.child_count[n]) inner.push_back(n);
  std::sort(inner.begin(), inner.end(), [&](uint32_t a, uint32_t b) { return v.step[a] < v.step[b]; });
  int64_t live = v.leaf_count;
  uint32_t k = 0;
  for (size_t i = 0; i < inner.size() && live != int64_t(count); ++i) {
    live += 1 - int64_t(v.child_count[inner[i]]);
    k = v.step[inner[i]];
  }
  REQUIRE(live == int64_t(count));
  std::vector<uint32_t> cut;
  for (uint32_t n = 0; n < v.node_count; ++n) {
    if (v.step[n] > k) continue;
    if (v.parent[n] == fas::rt::kNoNode || v.step[v.parent[n]] > k) cut.push_back(n);
  }
  return cut;
}

// Everything a baked asset must satisfy, read back with fas's reader and with tinygltf.
void checkBakedAsset(const std::string& path, size_t levels, bool compressed) {
  fas::ReadAsset r;
  std::string error;
  REQUIRE(fas::readAsset(path, r, error));
  REQUIRE(r.compressed == compressed);
  REQUIRE(r.asset.levels.size() == levels);
  const fas::rt::HierarchyView v = r.view();
  const uint32_t leaves = v.leaf_count;
  for (size_t l = 0; l < levels; ++l) {
    const auto& level = r.asset.levels[l];
    const auto& pts = r.level_points[l];
    INFO("level " << l << ": " << pts.size() << " points, ratio " << level.ratio);
    REQUIRE(level.ratio == Approx(std::pow(0.25, double(l))));
    const double target = level.ratio * leaves;
    // Within 1% of the target, unless the forest cannot go lower (its roots: isolated surfels).
    REQUIRE((std::fabs(double(pts.size()) - target) <= 0.01 * target + 1 || pts.size() <= v.root_count + 0.01 * target));
    for (float x : pts.positions) REQUIRE(std::isfinite(x));
    for (size_t i = 0; i < pts.size(); ++i) {
      const double len = std::hypot(pts.normals[3 * i], pts.normals[3 * i + 1], pts.normals[3 * i + 2]);
      REQUIRE(len == Approx(1.0).margin(compressed ? 2e-3 : 1e-5));
      REQUIRE(pts.radii[i] > 0.f);
      for (int c = 0; c < 3; ++c) REQUIRE((pts.colors[3 * i + c] >= 0.f && pts.colors[3 * i + c] <= 1.f));
    }
    if (l > 0) REQUIRE(level.geometric_error >= r.asset.levels[l - 1].geometric_error);
    // The hierarchy alone reproduces the stored level.
    const std::vector<uint32_t> cut = cutFromArrays(v, uint32_t(pts.size()));
    REQUIRE(std::set<uint32_t>(cut.begin(), cut.end()) == std::set<uint32_t>(level.nodes.begin(), level.nodes.end()));
    std::vector<float> cut_xyz;
    for (uint32_t n : cut)
      for (int c = 0; c < 3; ++c) cut_xyz.push_back(r.asset.pool.positions[3 * n + c]);
    if (!compressed) {
      REQUIRE(pointSet(cut_xyz) == pointSet(pts.positions));
    } else {
      // quantized: the i-th point is node level.nodes[i], within half a grid step
      double worst = 0;
      for (size_t i = 0; i < pts.size(); ++i)
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::fabs(double(pts.positions[3 * i + c]) - r.asset.pool.positions[3 * level.nodes[i] + c]));
      float lo[3], hi[3];
      for (int c = 0; c < 3; ++c) {
        lo[c] = hi[c] = r.asset.pool.positions[c];
        for (uint32_t n = 0; n < v.node_count; ++n) {
          lo[c] = std::min(lo[c], r.asset.pool.positions[3 * n + c]);
          hi[c] = std::max(hi[c], r.asset.pool.positions[3 * n + c]);
        }
      }
      const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
      REQUIRE(worst <= 0.51 * extent / 65532.0 + 1e-7);
    }
  }

  if (compressed) return;  // tinygltf 2.7 cannot decode EXT_meshopt_compression
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool glb = fas::fileExtension(path) == ".glb";
  REQUIRE((glb ? loader.LoadBinaryFromFile(&model, &err, &warn, path) : loader.LoadASCIIFromFile(&model, &err, &warn, path)));
  REQUIRE(model.meshes.size() == levels);
  REQUIRE(model.scenes[0].nodes == std::vector<int>{0});
  for (size_t l = 0; l < levels; ++l) {
    REQUIRE(model.nodes[l].name == "LOD" + std::to_string(l));
    const auto& prim = model.meshes[l].primitives[0];
    REQUIRE(prim.mode == TINYGLTF_MODE_POINTS);
    for (const char* a : {"POSITION", "NORMAL", "COLOR_0", "_RADIUS"}) REQUIRE(prim.attributes.count(a));
    REQUIRE(model.accessors[prim.attributes.at("POSITION")].count == r.level_points[l].size());
  }
  REQUIRE(model.extensions.count("FAS_surfel_hierarchy"));
}

}  // namespace

TEST_CASE("fas-bake usage") {
  const fas::test::ScratchDir scratch("fas_test_cli");
  const std::string& dir = scratch.path();
  SECTION("--help prints the usage on stdout and exits 0") {
    const Result r = runBake({"--help"}, dir);
    REQUIRE(r.code == 0);
    REQUIRE(r.out.find("usage: fas-bake INPUT OUTPUT") == 0);
    REQUIRE(r.err.empty());
  }
  SECTION("--version prints the version and exits 0") {
    const Result r = runBake({"--version"}, dir);
    REQUIRE(r.code == 0);
    REQUIRE(r.out.find("fas-bake fas ") == 0);
  }
  SECTION("an unknown flag is a one-line usage error, exit 1") {
    const Result r = runBake({"--frobnicate", "a.ply", "b.glb"}, dir);
    REQUIRE(r.code == 1);
    REQUIRE(r.err.find("fas-bake: unknown option \"--frobnicate\"") == 0);
    REQUIRE(lineCount(r.err) == 1);
  }
  SECTION("a bad value is a usage error naming the flag, exit 1") {
    for (const auto& args : std::vector<std::vector<std::string>>{{"--levels", "0"}, {"--levels", "x"}, {"--alpha", "2"},
                                                                  {"--ratios", "1,0.5,0.7"}, {"--order", "best"}, {"--seed", "-1"},
                                                                  {"--normal-neighbors", "2"}, {"--normal-neighbors", "257"}}) {
      std::vector<std::string> full = args;
      full.push_back("a.ply");
      full.push_back("b.glb");
      const Result r = runBake(full, dir);
      INFO(args[0] << " " << args[1] << ": " << r.err);
      REQUIRE(r.code == 1);
      REQUIRE(r.err.find("fas-bake: " + args[0] + ": ") == 0);
      REQUIRE(lineCount(r.err) == 1);
    }
  }
  SECTION("an unsupported output extension is a usage error") {
    const Result r = runBake({"a.ply", dir + "/b.obj"}, dir);
    REQUIRE(r.code == 1);
  }
  SECTION("a missing input is an input error naming the file, exit 2") {
    const Result r = runBake({"-q", dir + "/missing.ply", dir + "/out.glb"}, dir);
    REQUIRE(r.code == 2);
    REQUIRE(r.err.find("fas-bake: " + dir + "/missing.ply: ") == 0);
    REQUIRE(lineCount(r.err) == 1);
    REQUIRE_FALSE(exists(dir + "/out.glb"));
  }
  SECTION("an input that is not a model is an input error") {
    std::ofstream(dir + "/junk.ply") << "this is not a ply file\n";
    const Result r = runBake({"-q", dir + "/junk.ply", dir + "/out.glb"}, dir);
    REQUIRE(r.code == 2);
    REQUIRE(r.err.find("fas-bake: " + dir + "/junk.ply: ") == 0);
  }
  SECTION("an output in a missing directory is an output error before any work, exit 3") {
    const Result r = runBake({"-q", dir + "/missing.ply", dir + "/nodir/out.glb"}, dir);
    REQUIRE(r.code == 3);
    REQUIRE(r.err == "fas-bake: " + dir + "/nodir/out.glb: directory " + dir + "/nodir does not exist\n");
  }
}

TEST_CASE("fas-bake bakes real models") {
  FAS_REQUIRE_DATA("standardcyborg_sven/Expected.ply");
  const std::string sven = fas::test::dataPath("standardcyborg_sven/Expected.ply");
  const fas::test::ScratchDir scratch("fas_test_cli");
  const std::string& dir = scratch.path();

  SECTION("a colored surfel scan bakes to a valid .gltf + .bin with a report") {
    const Result r = runBake({sven, dir + "/sven.gltf", "--levels", "5", "--report", dir + "/report.json"}, dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    REQUIRE(r.err.find("fas-bake: wrote " + dir + "/sven.gltf: 5 levels") != std::string::npos);
    checkBakedAsset(dir + "/sven.gltf", 5, false);
    const auto j = nlohmann::json::parse(slurp(dir + "/report.json"));
    REQUIRE(j["levels"].size() == 5);
    REQUIRE(j["surfelize"]["color_source"] == "vertex");
    REQUIRE(j["input"]["vertices"] == 45428);
    REQUIRE(j["peak_memory_bytes"].get<uint64_t>() > 0);
    REQUIRE(j["options"]["coverage_guard_deg"] == 60.0);
    REQUIRE(j["options"]["size_guard"] == 4.0);
    REQUIRE(j["options"]["guard_release"] == 0.5);
    REQUIRE(j["options"]["guard_release_below"] == Approx(0.1));
    REQUIRE(j["options"]["forced_merge_deg"] == 90.0);
    REQUIRE(j["options"]["forced_merge_above"] == Approx(0.01));
    REQUIRE(j["options"]["early_forced_above"] == Approx(0.2));
    REQUIRE(j["hierarchy"]["early_forced"] == false);  // sven's first forced merge: about 9% live
    REQUIRE(j["hierarchy"]["first_forced_live"].get<uint64_t>() > 0);
    REQUIRE(j["hierarchy"]["first_forced_live"].get<uint64_t>() < 45428 / 5);
    REQUIRE(j["options"]["plane_fit"] == "centers");
    REQUIRE(j["options"]["reorder"] == "auto");
    REQUIRE(j["order"]["coherence"].get<double>() > 0.5);  // 0.618: a scan's order, kept
    REQUIRE(j["order"]["reordered"] == false);
    REQUIRE(j["options"]["points"] == false);
    REQUIRE(j["options"]["viewpoint"].is_null());
    REQUIRE(j["hierarchy"]["narrowed_merges"].get<uint64_t>() <= j["hierarchy"]["forced_merges"].get<uint64_t>());
    uint64_t total = 0;
    for (const auto& f : j["output"]["files"]) {
      struct stat st;
      REQUIRE(stat(f["path"].get<std::string>().c_str(), &st) == 0);
      REQUIRE(uint64_t(st.st_size) == f["bytes"].get<uint64_t>());
      total += uint64_t(st.st_size);
    }
    REQUIRE(j["output"]["total_bytes"] == total);
  }
  SECTION("the same input gives byte-identical files, with 1 or 2 threads") {
    REQUIRE(runBake({"-q", "--threads", "1", sven, dir + "/a.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--threads", "2", sven, dir + "/b.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--threads", "2", sven, dir + "/c.glb"}, dir).code == 0);
    const std::string a = slurp(dir + "/a.glb");
    REQUIRE(a.size() > 1000);
    REQUIRE(a == slurp(dir + "/b.glb"));
    REQUIRE(a == slurp(dir + "/c.glb"));
  }
  SECTION("--coverage-guard 0 is the paper's order: a different forest, reported as such") {
    REQUIRE(runBake({"-q", sven, dir + "/guarded.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--coverage-guard", "0", sven, dir + "/paper.glb", "--report", dir + "/paper.json"}, dir).code == 0);
    REQUIRE(slurp(dir + "/guarded.glb") != slurp(dir + "/paper.glb"));
    REQUIRE(nlohmann::json::parse(slurp(dir + "/paper.json"))["options"]["coverage_guard_deg"] == 0.0);
  }
  SECTION("--reorder always bakes the surfels in Morton order: another valid forest, reported") {
    REQUIRE(runBake({"-q", sven, dir + "/own.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--reorder", "always", sven, dir + "/morton.glb", "--report", dir + "/morton.json"}, dir).code == 0);
    checkBakedAsset(dir + "/morton.glb", 5, false);
    REQUIRE(slurp(dir + "/own.glb") != slurp(dir + "/morton.glb"));
    const auto j = nlohmann::json::parse(slurp(dir + "/morton.json"));
    REQUIRE(j["options"]["reorder"] == "always");
    REQUIRE(j["order"]["reordered"] == true);
  }
  SECTION("--compress writes a smaller GLB that reads back within the quantization step") {
    REQUIRE(runBake({"-q", sven, dir + "/plain.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--compress", sven, dir + "/small.glb"}, dir).code == 0);
    checkBakedAsset(dir + "/small.glb", 5, true);
    REQUIRE(slurp(dir + "/small.glb").size() < slurp(dir + "/plain.glb").size());
  }
  SECTION("a .ply output writes one PLY per level") {
    REQUIRE(runBake({"-q", "--levels", "3", sven, dir + "/lv.ply"}, dir).code == 0);
    for (int l = 0; l < 3; ++l) REQUIRE(exists(dir + "/lv_lod" + std::to_string(l) + ".ply"));
    REQUIRE_FALSE(exists(dir + "/lv_lod3.ply"));
  }
  SECTION("-q prints nothing on success") {
    const Result r = runBake({"-q", sven, dir + "/q.glb"}, dir);
    REQUIRE(r.code == 0);
    REQUIRE(r.err.empty());
    REQUIRE(r.out.empty());
  }
  SECTION("a failed write leaves no partial asset") {
    // the .bin's name is taken by a directory: the .gltf must not appear either
    REQUIRE(mkdir((dir + "/f.bin").c_str(), 0755) == 0);
    const Result r = runBake({"-q", sven, dir + "/f.gltf"}, dir);
    REQUIRE(r.code == 3);
    REQUIRE(r.err.find("fas-bake: " + dir + "/f.bin") == 0);
    REQUIRE_FALSE(exists(dir + "/f.gltf"));
    // nothing else is left in the directory: no temporary files either
    std::set<std::string> names;
    if (DIR* d = opendir(dir.c_str())) {
      while (dirent* e = readdir(d)) names.insert(e->d_name);
      closedir(d);
    }
    REQUIRE(names == std::set<std::string>{".", "..", "f.bin", "stdout.txt", "stderr.txt"});
  }
  SECTION("--info describes the input and what was estimated, as text or JSON") {
    const Result t = runBake({"--info", sven}, dir);
    REQUIRE(t.code == 0);
    REQUIRE(t.out.find("45428 vertices") != std::string::npos);
    REQUIRE(t.out.find("color         vertex") != std::string::npos);
    const Result j = runBake({"--info", sven, "--json"}, dir);
    REQUIRE(j.code == 0);
    const auto doc = nlohmann::json::parse(j.out);
    REQUIRE(doc["surfelize"]["surfels"] == 45428);
    REQUIRE(doc["surfelize"]["radii_estimated"] == false);
  }
}

TEST_CASE("fas-bake bakes the Bunny") {
  FAS_REQUIRE_DATA("bunny/bun_zipper.ply");
  const fas::test::ScratchDir scratch("fas_test_cli");
  const std::string& dir = scratch.path();
  const Result r = runBake({"-q", fas::test::dataPath("bunny/bun_zipper.ply"), dir + "/bunny.glb", "--levels", "5"}, dir);
  INFO(r.err);
  REQUIRE(r.code == 0);
  checkBakedAsset(dir + "/bunny.glb", 5, false);
}

TEST_CASE("fas-bake --points --viewpoint and --plane-fit on the Bunny") {
  FAS_REQUIRE_DATA("bunny/bun_zipper.ply");
  const std::string bunny = fas::test::dataPath("bunny/bun_zipper.ply");
  const fas::test::ScratchDir scratch("fas_test_cli");
  const std::string& dir = scratch.path();
  SECTION("--points estimates the vertices' normals and radii; --viewpoint orients them without propagation") {
    const Result mesh = runBake({"--info", bunny, "--json"}, dir);
    REQUIRE(mesh.code == 0);
    REQUIRE(nlohmann::json::parse(mesh.out)["surfelize"]["from_mesh"] == true);
    const Result points = runBake({"--info", "--points", bunny, "--json"}, dir);
    REQUIRE(points.code == 0);
    const auto p = nlohmann::json::parse(points.out)["surfelize"];
    REQUIRE(p["from_mesh"] == false);
    REQUIRE(p["surfels"] == 35947);
    REQUIRE(p["normals_estimated"] == true);
    REQUIRE(p["radii_estimated"] == true);
    REQUIRE(p["orientation_components"].get<uint64_t>() > 0);
    const Result view = runBake({"--info", "--points", "--viewpoint", "0,0,1", bunny, "--json"}, dir);
    REQUIRE(view.code == 0);
    REQUIRE(nlohmann::json::parse(view.out)["surfelize"]["orientation_components"] == 0);
  }
  SECTION("--normal-neighbors sets the PCA neighborhood; a bake reports it") {
    const Result wide = runBake({"--info", "--points", "--normal-neighbors", "48", bunny}, dir);
    REQUIRE(wide.code == 0);
    REQUIRE(wide.out.find("PCA, k = 48") != std::string::npos);
    REQUIRE(runBake({"-q", "--points", "--levels", "2", "--normal-neighbors", "24", bunny, dir + "/k24.glb", "--report",
                     dir + "/k24.json"}, dir).code == 0);
    const auto j = nlohmann::json::parse(slurp(dir + "/k24.json"));
    REQUIRE(j["options"]["normal_neighbors"] == 24);
    REQUIRE(j["surfelize"]["normals_exactly_planar"] == 0);  // a mesh's vertices are never flat 25 at a time
  }
  SECTION("--plane-fit disks bakes another forest and reports it") {
    REQUIRE(runBake({"-q", "--levels", "2", bunny, dir + "/centers.glb"}, dir).code == 0);
    REQUIRE(runBake({"-q", "--levels", "2", "--plane-fit", "disks", bunny, dir + "/disks.glb", "--report",
                     dir + "/disks.json"}, dir).code == 0);
    checkBakedAsset(dir + "/disks.glb", 2, false);
    REQUIRE(slurp(dir + "/centers.glb") != slurp(dir + "/disks.glb"));
    const auto j = nlohmann::json::parse(slurp(dir + "/disks.json"));
    REQUIRE(j["options"]["plane_fit"] == "disks");
  }
}

TEST_CASE("fas-bake reads the office scan's PCD: its viewpoint orients the normals") {
  FAS_REQUIRE_DATA("pcl_office1/office1.pcd");
  const std::string office = fas::test::dataPath("pcl_office1/office1.pcd");
  const fas::test::ScratchDir scratch("fas_test_cli");
  const std::string& dir = scratch.path();
  const Result info = runBake({"--info", office, "--json"}, dir);
  INFO(info.err);
  REQUIRE(info.code == 0);
  const auto j = nlohmann::json::parse(info.out);
  REQUIRE(j["input"]["format"] == "pcd-binary-compressed");
  REQUIRE(j["input"]["vertices"] == 307200);
  REQUIRE(j["surfelize"]["surfels"] == 254456);
  REQUIRE(j["surfelize"]["viewpoint_from_model"] == true);
  REQUIRE(j["surfelize"]["orientation_components"] == 0);  // no propagation
  const Result none = runBake({"--info", office, "--json", "--viewpoint", "none"}, dir);
  REQUIRE(none.code == 0);
  const auto k = nlohmann::json::parse(none.out);
  REQUIRE(k["surfelize"]["viewpoint_from_model"] == false);
  REQUIRE(k["surfelize"]["orientation_components"].get<uint64_t>() > 0);
}

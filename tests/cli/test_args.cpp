#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "common/synthetic.h"
#include "progress.h"

namespace {

fas::cli::ParseResult parse(std::vector<std::string> args) {
  args.insert(args.begin(), "fas-bake");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  return fas::cli::parseBakeArgs(int(argv.size()), argv.data());
}

}  // namespace

TEST_CASE("parseBakeArgs") {
  SECTION("two file names bake with the default config") {
    const auto r = parse({"in.ply", "out.glb"});
    REQUIRE(r.ok);
    REQUIRE(r.args.mode == fas::cli::Mode::Bake);
    REQUIRE(r.args.input == "in.ply");
    REQUIRE(r.args.output == "out.glb");
    REQUIRE(r.args.config.levels.ratios == fas::defaultLevelRatios(5));
    REQUIRE(r.args.config.simplify.order == fas::CollapseOrder::Cost);
    REQUIRE(r.args.config.simplify.coverage_guard_deg == 60.f);
    REQUIRE(r.args.config.simplify.size_guard == 4.f);
    REQUIRE(r.args.config.simplify.guard_release == 0.5f);
    REQUIRE(r.args.config.simplify.guard_release_below == 0.1f);
    REQUIRE(r.args.config.simplify.forced_merge_deg == 90.f);
    REQUIRE(r.args.config.simplify.forced_merge_above == 0.01f);
    REQUIRE(r.args.config.simplify.early_forced_above == 0.2f);
    REQUIRE_FALSE(r.args.config.compress);
    REQUIRE_FALSE(r.args.config.simplify.plane_of_disks);
    REQUIRE_FALSE(r.args.config.surfelize.ignore_triangles);
    REQUIRE_FALSE(r.args.config.surfelize.has_viewpoint);
    REQUIRE(r.args.config.surfelize.use_model_viewpoint);  // a PCD depth frame's own
    REQUIRE(r.args.config.reorder == fas::SpatialReorder::Auto);
  }
  SECTION("every flag maps onto the config, with a value after a space or '='") {
    const auto r = parse({"--levels=3", "--alpha", "0.25", "--coverage-guard=0", "--size-guard", "6.5", "--guard-release=0.25", "--guard-release-below", "0.3", "--forced-merge-limit=120", "--forced-merge-above", "0", "--order", "random", "--seed", "18446744073709551615",
                          "--threads=2", "--compress", "--texture", "t.png", "--report", "r.json", "-q", "in.obj", "out.gltf"});
    REQUIRE(r.ok);
    REQUIRE(r.args.config.levels.ratios == fas::defaultLevelRatios(3));
    REQUIRE(r.args.config.simplify.alpha == 0.25f);
    REQUIRE(r.args.config.simplify.coverage_guard_deg == 0.f);
    REQUIRE(r.args.config.simplify.size_guard == 6.5f);
    REQUIRE(r.args.config.simplify.guard_release == 0.25f);
    REQUIRE(r.args.config.simplify.guard_release_below == 0.3f);
    REQUIRE(r.args.config.simplify.forced_merge_deg == 120.f);
    REQUIRE(r.args.config.simplify.forced_merge_above == 0.f);
    REQUIRE(parse({"--forced-merge-limit", "0", "a.ply", "b.glb"}).args.config.simplify.forced_merge_deg == 0.f);
    // A limit asked for holds for early forced merges too.
    REQUIRE(parse({"--forced-merge-limit", "90", "a.ply", "b.glb"}).args.config.simplify.early_forced_above == 1.f);
    REQUIRE(r.args.config.simplify.order == fas::CollapseOrder::Random);
    REQUIRE(r.args.config.simplify.seed == 18446744073709551615ull);
    REQUIRE(r.args.config.threads == 2);
    REQUIRE(r.args.config.compress);
    REQUIRE(r.args.texture == "t.png");
    REQUIRE(r.args.report_path == "r.json");
    REQUIRE(r.args.quiet);
    const auto scan = parse({"--plane-fit=disks", "--points", "--viewpoint", "1.5,-2,3e2", "in.ply", "out.glb"});
    REQUIRE(scan.ok);
    REQUIRE(scan.args.config.simplify.plane_of_disks);
    REQUIRE(scan.args.config.surfelize.ignore_triangles);
    REQUIRE(scan.args.config.surfelize.has_viewpoint);
    REQUIRE(scan.args.config.surfelize.viewpoint[0] == 1.5f);
    REQUIRE(scan.args.config.surfelize.viewpoint[1] == -2.f);
    REQUIRE(scan.args.config.surfelize.viewpoint[2] == 300.f);
    REQUIRE_FALSE(parse({"--plane-fit", "centers", "a.ply", "b.glb"}).args.config.simplify.plane_of_disks);
    REQUIRE(parse({"--reorder", "always", "a.ply", "b.glb"}).args.config.reorder == fas::SpatialReorder::Always);
    REQUIRE(parse({"--reorder=never", "a.ply", "b.glb"}).args.config.reorder == fas::SpatialReorder::Never);
    REQUIRE(parse({"--reorder", "auto", "a.ply", "b.glb"}).args.config.reorder == fas::SpatialReorder::Auto);
    // --points and --viewpoint change what is baked, so --info shows their estimates too.
    const auto info = parse({"--info", "--points", "--viewpoint=0,0,0", "in.obj"});
    REQUIRE(info.ok);
    REQUIRE(info.args.config.surfelize.ignore_triangles);
    REQUIRE(info.args.config.surfelize.has_viewpoint);
    // 'none': propagation even where the file records a viewpoint; a later X,Y,Z still counts.
    const auto none = parse({"--viewpoint", "none", "in.pcd", "out.glb"});
    REQUIRE(none.ok);
    REQUIRE_FALSE(none.args.config.surfelize.has_viewpoint);
    REQUIRE_FALSE(none.args.config.surfelize.use_model_viewpoint);
    REQUIRE(parse({"--viewpoint=none", "--viewpoint", "1,2,3", "in.pcd", "out.glb"}).args.config.surfelize.has_viewpoint);
  }
  SECTION("--ratios overrides --levels and must agree with it when both are given") {
    auto r = parse({"--ratios", "1,0.5,0.1", "a.ply", "b.glb"});
    REQUIRE(r.ok);
    REQUIRE(r.args.config.levels.ratios == std::vector<double>{1.0, 0.5, 0.1});
    REQUIRE(parse({"--levels", "3", "--ratios", "1,0.5,0.1", "a.ply", "b.glb"}).ok);
    r = parse({"--levels", "4", "--ratios", "1,0.5,0.1", "a.ply", "b.glb"});
    REQUIRE_FALSE(r.ok);
    REQUIRE(r.error.find("disagrees") != std::string::npos);
  }
  SECTION("bad values are usage errors naming the flag") {
    for (const auto& bad : std::vector<std::vector<std::string>>{
             {"--levels", "0"}, {"--levels", "33"}, {"--levels", "2x"}, {"--alpha", "1.5"}, {"--alpha", "nan"},
             {"--coverage-guard", "-1"}, {"--coverage-guard", "181"}, {"--coverage-guard", "x"},
             {"--size-guard", "0.5"}, {"--size-guard", "-1"}, {"--size-guard", "inf"}, {"--size-guard", "x"},
             {"--guard-release", "-0.5"}, {"--guard-release", "17"}, {"--guard-release", "nan"}, {"--guard-release", "x"},
             {"--guard-release-below", "0"}, {"--guard-release-below", "1.5"}, {"--guard-release-below", "nan"},
             {"--forced-merge-limit", "-1"}, {"--forced-merge-limit", "181"}, {"--forced-merge-limit", "x"},
             {"--forced-merge-above", "1"}, {"--forced-merge-above", "-0.1"}, {"--forced-merge-above", "nan"},
             {"--alpha", "0x1p-2"}, {"--ratios", "1,,0.5"}, {"--ratios", "0.5,1"}, {"--ratios", "1,0"},
             {"--order", "cost"}, {"--reorder", "yes"}, {"--reorder", ""}, {"--plane-fit", "disk"}, {"--plane-fit", ""}, {"--viewpoint", "1,2"},
             {"--viewpoint", "1,2,3,4"}, {"--viewpoint", "1,,3"}, {"--viewpoint", "1,2,x"}, {"--viewpoint", "1,2,nan"},
             {"--viewpoint", "1,2,1e39"}, {"--viewpoint", ""}, {"--viewpoint", "None"}, {"--seed", "-3"}, {"--seed", "18446744073709551616"}, {"--threads", "99999"}}) {
      const auto r = parse({bad[0], bad[1], "a.ply", "b.glb"});
      INFO(bad[0] << " " << bad[1]);
      REQUIRE_FALSE(r.ok);
      REQUIRE(r.error.find(bad[0] + ":") == 0);
    }
  }
  SECTION("unknown flags, missing values and wrong file counts are usage errors") {
    REQUIRE_FALSE(parse({"--nope", "a.ply", "b.glb"}).ok);
    REQUIRE_FALSE(parse({"a.ply", "b.glb", "--levels"}).ok);
    REQUIRE_FALSE(parse({"a.ply"}).ok);
    REQUIRE_FALSE(parse({}).ok);
    REQUIRE_FALSE(parse({"a.ply", "b.glb", "c.glb"}).ok);
    REQUIRE_FALSE(parse({"--compress=1", "a.ply", "b.glb"}).ok);
    REQUIRE_FALSE(parse({"a.ply", "b.obj"}).ok);
    REQUIRE_FALSE(parse({"--compress", "a.ply", "b.ply"}).ok);
    REQUIRE_FALSE(parse({"--json", "a.ply", "b.glb"}).ok);
    REQUIRE_FALSE(parse({"--points=1", "a.ply", "b.glb"}).ok);
  }
  SECTION("an argument with control characters is quoted on one line, escaped") {
    const auto r = parse({"-out\nput\r\x01", "in.ply", "out.glb"});
    REQUIRE_FALSE(r.ok);
    REQUIRE(r.error == "unknown option \"-out\\x0aput\\x0d\\x01\"");
    const auto long_value = parse({"--levels", std::string(200, '9'), "in.ply", "out.glb"});
    REQUIRE_FALSE(long_value.ok);
    REQUIRE(long_value.error == "--levels: expected an integer from 1 to 32, got \"" + std::string(80, '9') + "...\"");
  }
  SECTION("an empty file name is a usage error, for a bake and for --info") {
    REQUIRE(parse({"", "out.glb"}).error == "empty file name");
    REQUIRE(parse({"--info", ""}).error == "empty file name");
  }
  SECTION("output extensions are case-insensitive") {
    const auto r = parse({"in.ply", "OUT.GLB"});
    REQUIRE(r.ok);
    REQUIRE(r.args.output == "OUT.GLB");
    REQUIRE_FALSE(parse({"in.ply", "out.glbx"}).ok);
  }
  SECTION("--info takes one input, --json optional") {
    auto r = parse({"--info", "a.ply", "--json"});
    REQUIRE(r.ok);
    REQUIRE(r.args.mode == fas::cli::Mode::Info);
    REQUIRE(r.args.input == "a.ply");
    REQUIRE(r.args.json);
    REQUIRE_FALSE(parse({"--info"}).ok);
    REQUIRE_FALSE(parse({"--info", "a.ply", "b.glb"}).ok);
  }
  SECTION("--help and --version win over everything else") {
    REQUIRE(parse({"--help", "--nothing-else-matters"}).ok == false);  // unknown flags still fail first
    REQUIRE(parse({"a.ply", "-h"}).args.mode == fas::cli::Mode::Help);
    REQUIRE(parse({"--version"}).args.mode == fas::cli::Mode::Version);
  }
  SECTION("a double dash ends the options, so file names may start with '-'") {
    const auto r = parse({"--", "-in.ply", "-out.glb"});
    REQUIRE(r.ok);
    REQUIRE(r.args.input == "-in.ply");
  }
  SECTION("random argument vectors never crash and fail with a message") {
    fas::test::Rng rng(3);
    const std::vector<std::string> pieces = {"--levels", "--ratios", "--alpha", "--order", "--seed", "--threads", "--info",
                                             "--json", "-q", "--compress", "a.ply", "b.glb", "5", "0.5", "1,0.5", "=", "--",
                                             "", "-", "--levels=", "--x", "random", "fas", "c.gltf", "1e999"};
    for (int t = 0; t < 2000; ++t) {
      std::vector<std::string> args;
      const int n = int(rng.next() % 7);
      for (int i = 0; i < n; ++i) args.push_back(pieces[rng.next() % pieces.size()]);
      const auto r = parse(args);
      if (!r.ok) REQUIRE_FALSE(r.error.empty());
    }
  }
}

TEST_CASE("progress lines: in place on a terminal, a line per stage and every 10 s in a log", "[cli]") {
  using Clock = Progress::Clock;
  const auto at = [](double seconds) {
    return Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  };
  // What a Progress (terminal or log, enabled or quiet) writes for the updates `run` makes.
  auto written = [](bool tty, bool enabled, auto&& run) {
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::tmpfile(), &std::fclose);
    REQUIRE(f);
    Progress p;
    p.out = f.get();
    p.tty = tty;
    p.enabled = enabled;
    run(p);
    p.finish();
    std::string s;
    std::rewind(f.get());
    for (int c; (c = std::fgetc(f.get())) != EOF;) s.push_back(char(c));
    return s;
  };
  SECTION("log") {
    REQUIRE(written(false, true, [&](Progress& p) {
              p.update("simplify", 0.f, at(0));
              p.update("simplify", 0.2f, at(5));     // within 10 s of the stage's line: nothing
              p.update("simplify", 0.4f, at(10.5));  // a line
              p.update("simplify", 0.5f, at(15));    // within 10 s of that line: nothing
              p.update("simplify", 0.5f, at(21));    // the same percentage, but 10 s on: it is alive
              p.update("levels", 0.f, at(22));
            }) == "fas-bake: simplify ...\nfas-bake: simplify 40%\nfas-bake: simplify 50%\nfas-bake: levels ...\n");
  }
  SECTION("terminal") {
    REQUIRE(written(true, true, [&](Progress& p) {
              p.update("read", 0.f, at(0));
              p.update("read", 0.f, at(1));  // the same percentage: not rewritten
              p.update("read", 1.f, at(20));
              p.update("write", 0.5f, at(21));
            }) == "\rfas-bake: read         0%\rfas-bake: read       100%\rfas-bake: read       done\n"
                  "\rfas-bake: write       50%\rfas-bake: write      done\n");
  }
  SECTION("quiet") {
    REQUIRE(written(false, false, [&](Progress& p) {
              p.update("read", 0.f, at(0));
              p.update("read", 1.f, at(30));
            }).empty());
  }
}

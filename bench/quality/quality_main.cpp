// bench_quality: checks the paper's quality claims on real models (docs/quality.md).
//
// For each model, read and surfelized exactly as fas-bake does, and for each target ratio:
//   FAS     fas::simplify (cost order, default config), cut at the target count
//   RAND    fas::simplify with CollapseOrder::Random (the paper's baseline), same cut
//   VOXEL   voxel-grid clustering (baselines.h), cell size bisected to the target count
//   MESHOPT meshopt_simplifyPoints (baselines.h), closest count it reaches
// every metric of docs/metrics.md (surfel-set and image-space). Then an alpha sweep (paper
// Fig. 6): FAS at alpha 0, 0.25, 0.5, 0.75, 1 at 15%.
//
// Output: Markdown on stdout (or --out FILE) with tables and verdicts on the claims, and PNG
// plots in --plots DIR. All numbers but the timings are deterministic.
//
//   bench_quality --data DIR [--out FILE] [--plots DIR] [--size N] [--threads N] [--only NAME]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "fas/baker/baselines.h"
#include "fas/baker/cut.h"
#include "fas/baker/evaluate.h"
#include "fas/baker/plot.h"
#include "fas/baker/simplify.h"
#include "fas/baker/surfelize.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"
#include "fas/formats/model_reader.h"

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct ModelSpec {
  const char* name;
  const char* file;
  const char* texture;  // "" = none
  const char* note;
};

const ModelSpec kModels[] = {
    {"igea", "igea/igea.ply", "", "geometry only; paper-style surfels, 4 per triangle of the tristrip mesh"},
    {"spot", "spot/spot_triangulated.obj", "spot/spot_texture.png", "textured mesh, 4 surfels per triangle"},
    {"duck", "duck/Duck.glb", "", "textured glTF mesh, 4 surfels per triangle"},
    {"frag_115", "open3d_frag115/frag_115.ply", "", "RGB-D scan mesh with vertex colors, 4 surfels per triangle"},
    {"sven", "standardcyborg_sven/Expected.ply", "", "real surfel scan (positions, normals, radii, sRGB colors)"},
    {"office1", "pcl_office1/office1.pcd", "",
     "a Kinect depth frame (PCL's organized PCD, as published): points with sRGB colors; normals estimated and "
     "turned to its viewpoint, radii from spacing"},
};

const double kRatios[] = {0.2, 0.1};
const double kSweepRatio = 0.15;
const float kAlphas[] = {0.f, 0.25f, 0.5f, 0.75f, 1.f};
const char* const kSweepModels[] = {"spot", "sven"};

struct Row {
  std::string method;
  double ratio = 0.0;
  size_t target = 0;
  fas::LevelEvaluation eval;
};

std::string fmt(double v, const char* f) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// The live set of `h` closest to `target` surfels; returns how many of them are input surfels
// that no collapse touched.
size_t cutCloud(fas::SurfelCloud& out, const fas::SurfelHierarchy& h, size_t target) {
  const uint32_t k = fas::collapsesForCount(h, target);
  std::vector<uint32_t> nodes;
  fas::cutAfterCollapses(nodes, h, k);
  size_t leaves = 0;
  for (uint32_t n : nodes) leaves += n < h.leaf_count ? 1 : 0;
  out = fas::SurfelCloud{};
  out.has_color = h.surfels.has_color;
  out.resize(nodes.size());
  for (size_t j = 0; j < nodes.size(); ++j) {
    const size_t n = nodes[j];
    for (int c = 0; c < 3; ++c) {
      out.positions[3 * j + c] = h.surfels.positions[3 * n + c];
      out.normals[3 * j + c] = h.surfels.normals[3 * n + c];
      out.colors[3 * j + c] = h.surfels.colors[3 * n + c];
    }
    out.radii[j] = h.surfels.radii[n];
  }
  return leaves;
}

std::string tableHeader() {
  return "| method | ratio | surfels | geo rms | geo max | rev rms | rev max | normal (deg) | color rmse | color PSNR (dB) | "
         "coverage | image PSNR (dB) | SSIM |\n"
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
}

std::string tableRow(const Row& r) {
  const fas::SurfelSetError& e = r.eval.set;
  return "| " + r.method + " | " + fmt(r.ratio, "%.2f") + " | " + std::to_string(e.count) + " | " +
         fmt(e.geo_rms, "%.3e") + " | " + fmt(e.geo_max, "%.3e") + " | " + fmt(e.rev_rms, "%.3e") + " | " +
         fmt(e.rev_max, "%.3e") + " | " + fmt(e.normal_mean_deg, "%.2f") + " | " + fmt(e.color_rmse, "%.4f") + " | " +
         fmt(e.color_psnr, "%.2f") + " | " + fmt(e.coverage, "%.4f") + " | " + fmt(r.eval.image_psnr, "%.2f") + " | " +
         fmt(r.eval.image_ssim, "%.4f") + " |\n";
}

// One claim line: FAS's value against every other method at this ratio, for a "lower is
// better" metric.
std::string verdict(const std::vector<Row>& rows, double ratio, const char* metric_name,
                    double (*get)(const Row&)) {
  const Row* fas_row = nullptr;
  for (const Row& r : rows)
    if (r.method == "FAS" && r.ratio == ratio) fas_row = &r;
  if (!fas_row || std::isnan(get(*fas_row))) return "";
  std::string held, failed;
  for (const Row& r : rows) {
    if (r.ratio != ratio || r.method == "FAS") continue;
    const double a = get(*fas_row), b = get(r);
    const std::string item = r.method + " " + fmt(b, "%.4g");
    (a < b ? held : failed) += (a < b ? held : failed).empty() ? item : ", " + item;
  }
  std::string line = "- " + std::string(metric_name) + " at " + fmt(ratio * 100, "%.0f") + "%: FAS " +
                     fmt(get(*fas_row), "%.4g") + "; ";
  if (failed.empty())
    line += "**lower than all** (" + held + ")\n";
  else
    line += "**not lower than** " + failed + (held.empty() ? "" : "; lower than " + held) + "\n";
  return line;
}

double getGeo(const Row& r) { return r.eval.set.geo_rms; }
double getRev(const Row& r) { return r.eval.set.rev_rms; }
double getColor(const Row& r) { return r.eval.set.color_rmse; }
double getImage(const Row& r) { return -r.eval.image_psnr; }  // lower is better as -PSNR
double getOneMinusCoverage(const Row& r) { return 1.0 - r.eval.set.coverage; }

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir, out_path, plots_dir, only;
  uint32_t size = 160, threads = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_quality: %s needs a value\n", a.c_str());
        std::exit(1);
      }
      return argv[++i];
    };
    if (a == "--data") data_dir = value();
    else if (a == "--out") out_path = value();
    else if (a == "--plots") plots_dir = value();
    else if (a == "--only") only = value();
    else if (a == "--size") size = uint32_t(std::atoi(value().c_str()));
    else if (a == "--threads") threads = uint32_t(std::atoi(value().c_str()));
    else {
      std::fprintf(stderr, "usage: bench_quality --data DIR [--out FILE] [--plots DIR] [--size N] [--threads N] [--only MODEL]\n");
      return 1;
    }
  }
  if (data_dir.empty() || size < 16) {
    std::fprintf(stderr, "bench_quality: --data DIR is required (the folder of the real models); --size >= 16\n");
    return 1;
  }

  fas::EvaluateOptions eval_options;
  eval_options.render.width = eval_options.render.height = size;
  eval_options.threads = threads;
  eval_options.metrics.threads = threads;

  std::string md;
  md += "Generated by `scripts/quality.sh` (bench_quality); renders " + std::to_string(size) + " x " +
        std::to_string(size) + " px, 8 canonical views; coverage " +
        std::to_string(eval_options.metrics.coverage_samples_per_surfel) +
        " samples per surfel. Geometric errors are fractions of the bounding-box diagonal; definitions in "
        "docs/metrics.md.\n\n";
  std::string timing = "| model | surfels | surfelize (s) | FAS simplify (s) | RAND simplify (s) | evaluation (s) |\n"
                       "|---|---|---|---|---|---|\n";
  std::string claims;
  std::vector<fas::OutputFile> plots;
  std::vector<fas::PlotSeries> sweep_series;
  std::string sweep_md;

  for (const ModelSpec& spec : kModels) {
    if (!only.empty() && only != spec.name) continue;
    const auto t0 = Clock::now();
    const std::string path = data_dir + "/" + spec.file;
    fas::ReadOptions read_options;
    if (spec.texture[0]) read_options.texture_path = data_dir + "/" + spec.texture;
    fas::InputModel model;
    fas::ReadReport read_report;
    std::string error;
    if (!fas::readModel(path, read_options, model, read_report, error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      md += "## " + std::string(spec.name) + "\n\nskipped: " + error + "\n\n";
      continue;
    }
    fas::SurfelCloud original;
    fas::SurfelizeReport srep;
    fas::SurfelizeOptions sopt;
    sopt.threads = threads;
    fas::surfelize(original, srep, model, sopt);
    model = fas::InputModel{};
    const double t_surfelize = secondsSince(t0);
    std::fprintf(stderr, "%s: %zu surfels (%.1f s)\n", spec.name, original.size(), t_surfelize);

    fas::SimplifyConfig fas_config = fas::defaultSimplifyConfig();
    fas_config.threads = threads;
    auto t1 = Clock::now();
    fas::SurfelHierarchy fas_h;
    fas::simplify(fas_h, original, fas_config);
    const double t_fas = secondsSince(t1);
    fas::SimplifyConfig rand_config = fas_config;
    rand_config.order = fas::CollapseOrder::Random;
    t1 = Clock::now();
    fas::SurfelHierarchy rand_h;
    fas::simplify(rand_h, original, rand_config);
    const double t_rand = secondsSince(t1);
    std::fprintf(stderr, "%s: simplify FAS %.1f s, RAND %.1f s\n", spec.name, t_fas, t_rand);

    t1 = Clock::now();
    fas::ReferenceRenders reference;
    fas::renderReference(reference, original, eval_options);
    std::vector<Row> rows;
    std::string leaf_note;
    for (double ratio : kRatios) {
      const size_t target = size_t(std::llround(ratio * double(original.size())));
      fas::SurfelCloud level;
      auto add = [&](const char* method) {
        Row r;
        r.method = method;
        r.ratio = ratio;
        r.target = target;
        fas::evaluateLevel(r.eval, nullptr, original, reference, level, eval_options);
        rows.push_back(std::move(r));
      };
      const size_t fas_leaves = cutCloud(level, fas_h, target);
      const double fas_share = double(fas_leaves) / double(level.size());
      add("FAS");
      const size_t rand_leaves = cutCloud(level, rand_h, target);
      const double rand_share = double(rand_leaves) / double(level.size());
      add("RAND");
      leaf_note += "At " + fmt(ratio * 100, "%.0f") + "%, " + fmt(100 * fas_share, "%.1f") + "% of FAS's and " +
                   fmt(100 * rand_share, "%.1f") + "% of RAND's surfels are input surfels no collapse touched" +
                   (level.size() > target + target / 100 ? " (RAND's forest ends at " + std::to_string(level.size()) +
                                                               " roots: its cut cannot reach the target)"
                                                         : "") +
                   ". ";
      fas::voxelGridSimplify(level, original, target);
      add("VOXEL");
      fas::meshoptSimplifyPoints(level, original, target);
      add("MESHOPT");
    }
    const double t_eval = secondsSince(t1);
    timing += "| " + std::string(spec.name) + " | " + std::to_string(original.size()) + " | " +
              fmt(t_surfelize, "%.1f") + " | " + fmt(t_fas, "%.1f") + " | " + fmt(t_rand, "%.1f") + " | " +
              fmt(t_eval, "%.1f") + " |\n";

    md += "## " + std::string(spec.name) + "\n\n`" + spec.file + "`: " + spec.note + "; " +
          std::to_string(original.size()) + " surfels, color: " + srep.color_source + ".\n\n";
    md += tableHeader();
    for (const Row& r : rows) md += tableRow(r);
    md += "\n" + leaf_note + "MESHOPT keeps a subset of the input, so its rev error is 0 by construction.\n\n";
    claims += "### " + std::string(spec.name) + "\n\n";
    for (double ratio : kRatios) {
      claims += verdict(rows, ratio, "geo rms", getGeo);
      claims += verdict(rows, ratio, "rev rms", getRev);
      claims += verdict(rows, ratio, "color rmse", getColor);
      claims += verdict(rows, ratio, "1 - coverage", getOneMinusCoverage);
      claims += verdict(rows, ratio, "-image PSNR", getImage);
    }
    claims += "\n";

    // Alpha sweep (paper Fig. 6).
    bool sweep = false;
    for (const char* m : kSweepModels) sweep = sweep || std::strcmp(m, spec.name) == 0;
    if (sweep && original.has_color) {
      const size_t target = size_t(std::llround(kSweepRatio * double(original.size())));
      sweep_md += "### " + std::string(spec.name) + " at " + fmt(kSweepRatio * 100, "%.0f") + "% (" +
                  std::to_string(target) + " surfels)\n\n";
      sweep_md += "| alpha | surfels | geo rms | geo max | rev rms | normal (deg) | color rmse | color PSNR (dB) | coverage | image PSNR (dB) | SSIM |\n"
                  "|---|---|---|---|---|---|---|---|---|---|---|\n";
      fas::PlotSeries geo{std::string(spec.name) + " geo rms x100", {}, {}};
      fas::PlotSeries col{std::string(spec.name) + " color rmse", {}, {}};
      for (float alpha : kAlphas) {
        fas::SimplifyConfig c = fas_config;
        c.alpha = alpha;
        fas::SurfelHierarchy h;
        fas::simplify(h, original, c);
        fas::SurfelCloud level;
        cutCloud(level, h, target);
        fas::LevelEvaluation e;
        fas::evaluateLevel(e, nullptr, original, reference, level, eval_options);
        sweep_md += "| " + fmt(alpha, "%.2f") + " | " + std::to_string(e.set.count) + " | " + fmt(e.set.geo_rms, "%.4e") +
                    " | " + fmt(e.set.geo_max, "%.3e") + " | " + fmt(e.set.rev_rms, "%.4e") + " | " +
                    fmt(e.set.normal_mean_deg, "%.2f") + " | " + fmt(e.set.color_rmse, "%.5f") + " | " +
                    fmt(e.set.color_psnr, "%.2f") + " | " + fmt(e.set.coverage, "%.4f") + " | " +
                    fmt(e.image_psnr, "%.2f") + " | " + fmt(e.image_ssim, "%.4f") + " |\n";
        geo.x.push_back(alpha);
        geo.y.push_back(100.0 * e.set.geo_rms);
        col.x.push_back(alpha);
        col.y.push_back(e.set.color_rmse);
        std::fprintf(stderr, "%s: alpha %.2f geo %.4e color %.5f\n", spec.name, alpha, e.set.geo_rms, e.set.color_rmse);
      }
      {
        // The voxel grid at the same count, for scale.
        fas::SurfelCloud level;
        fas::voxelGridSimplify(level, original, target);
        fas::LevelEvaluation e;
        fas::evaluateLevel(e, nullptr, original, reference, level, eval_options);
        sweep_md += "| VOXEL | " + std::to_string(e.set.count) + " | " + fmt(e.set.geo_rms, "%.4e") + " | " +
                    fmt(e.set.geo_max, "%.3e") + " | " + fmt(e.set.rev_rms, "%.4e") + " | " +
                    fmt(e.set.normal_mean_deg, "%.2f") + " | " + fmt(e.set.color_rmse, "%.5f") + " | " +
                    fmt(e.set.color_psnr, "%.2f") + " | " + fmt(e.set.coverage, "%.4f") + " | " +
                    fmt(e.image_psnr, "%.2f") + " | " + fmt(e.image_ssim, "%.4f") + " |\n";
      }
      sweep_md += "\n";
      sweep_series.push_back(geo);
      sweep_series.push_back(col);
    }

    // Per-model plot: geo rms and color rmse of every method against the count.
    if (!plots_dir.empty()) {
      std::vector<fas::PlotSeries> series;
      for (const char* method : {"FAS", "RAND", "VOXEL", "MESHOPT"}) {
        fas::PlotSeries g{std::string(method) + " geo rms", {}, {}};
        for (const Row& r : rows)
          if (r.method == method) {
            g.x.push_back(double(r.eval.set.count));
            g.y.push_back(r.eval.set.geo_rms);
          }
        series.push_back(g);
      }
      if (original.has_color)
        for (const char* method : {"FAS", "RAND", "VOXEL", "MESHOPT"}) {
          fas::PlotSeries c{std::string(method) + " color rmse", {}, {}};
          for (const Row& r : rows)
            if (r.method == method) {
              c.x.push_back(double(r.eval.set.count));
              c.y.push_back(r.eval.set.color_rmse);
            }
          series.push_back(c);
        }
      fas::PlotOptions po;
      po.title = std::string(spec.name) + ": error vs surfels";
      po.x_label = "surfels (log)";
      po.y_label = "error (log)";
      fas::Image img;
      fas::drawPlot(img, series, po);
      std::vector<uint8_t> png;
      if (fas::encodePng(img.rgba.data(), img.width, img.height, 4, png, error))
        plots.push_back({plots_dir + "/" + spec.name + "_error.png", std::move(png)});
      md += "![" + std::string(spec.name) + " error against surfel count](quality/" + spec.name + "_error.png)\n\n";
    }
  }

  std::string doc = md;
  doc += "## Claims\n\nFAS against RAND, VOXEL and MESHOPT at the same target count (lower is better; for image PSNR "
         "the negated PSNR is compared).\n\n" + claims;
  if (!sweep_md.empty()) {
    doc += "## Alpha sweep (paper Fig. 6)\n\nExpected: higher alpha gives lower geometric error and higher color error.\n\n" +
           sweep_md;
    if (!plots_dir.empty()) {
      fas::PlotOptions po;
      po.log_x = false;
      po.title = "alpha sweep at 15%";
      po.x_label = "alpha";
      po.y_label = "error (log)";
      fas::Image img;
      fas::drawPlot(img, sweep_series, po);
      std::vector<uint8_t> png;
      std::string error;
      if (fas::encodePng(img.rgba.data(), img.width, img.height, 4, png, error))
        plots.push_back({plots_dir + "/alpha_sweep.png", std::move(png)});
      doc += "![alpha sweep](quality/alpha_sweep.png)\n\n";
    }
  }
  doc += "## Timings (this run; not deterministic)\n\n" + timing + "\n";

  std::string error;
  if (!plots.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(plots_dir, ec);
    if (!fas::writeFilesAtomic(plots, error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 3;
    }
  }
  if (out_path.empty()) {
    std::fwrite(doc.data(), 1, doc.size(), stdout);
  } else if (!fas::writeFileAtomic(out_path, doc.data(), doc.size(), error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 3;
  }
  return 0;
}

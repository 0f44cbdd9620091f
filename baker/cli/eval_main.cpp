// fas-eval: measures a baked asset against its original (docs/metrics.md).
//
//   fas-eval ORIGINAL OUTPUT.gltf [--report DIR] [--json FILE] [options]
//
// The original is read and surfelized exactly as fas-bake does (readModel + surfelize with the
// same options); each level of the asset is read as stored (dequantized when quantized) and
// compared with the surfel-set metrics and with renders from the canonical views.
// Exit codes: 0 success, 1 usage, 2 input (original or asset unreadable), 3 output not written.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "fas/baker/evaluate.h"
#include "fas/baker/plot.h"
#include "fas/baker/surfelize.h"
#include "fas/baker/version.h"
#include "fas/data/color.h"
#include "fas/formats/asset_reader.h"
#include "fas/formats/exr.h"
#include "fas/formats/image.h"
#include "fas/formats/io.h"
#include "fas/formats/model_reader.h"

namespace {

constexpr int kExitUsage = 1;
constexpr int kExitInput = 2;
constexpr int kExitOutput = 3;

void printUsage(FILE* f) {
  std::fprintf(f,
               "usage: fas-eval ORIGINAL OUTPUT.gltf [--report DIR] [--json FILE] [options]\n"
               "\n"
               "Compares every level of a baked asset with the original it was baked from.\n"
               "Without --json or --report the JSON goes to standard output.\n"
               "\n"
               "  --report DIR     write DIR/report.html with the level table, previews of each level\n"
               "                   beside the original, an error plot (PNG) and the renders as EXR\n"
               "  --json FILE      write the metrics as JSON to FILE ('-' = standard output)\n"
               "  --size N         render resolution, N x N pixels (default 256)\n"
               "  --samples N      coverage samples per original surfel (default 4)\n"
               "  --no-images      skip the renders (no image PSNR/SSIM)\n"
               "  --texture PATH   texture for an OBJ without .mtl (as fas-bake)\n"
               "  --points         treat a mesh as its vertices only (as fas-bake --points)\n"
               "  --viewpoint X,Y,Z|none  sensor position of a single-view scan (as fas-bake --viewpoint)\n"
               "  --normal-neighbors K  neighbors of an estimated normal (as fas-bake --normal-neighbors)\n"
               "  --threads N      worker threads (default: all cores); results do not depend on it\n"
               "  --help           this text\n");
}

bool parseUint(const char* s, uint32_t& out, uint32_t lo, uint32_t hi) {
  char* end = nullptr;
  const unsigned long v = std::strtoul(s, &end, 10);
  if (!end || *end != '\0' || end == s || v < lo || v > hi) return false;
  out = uint32_t(v);
  return true;
}

// JSON number, or null for NaN / infinity (JSON has neither).
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += char(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += char(c);
    }
  }
  return out + "\"";
}

std::string htmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

std::string fixed(double v, const char* fmt) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[48];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

struct LevelRow {
  size_t index = 0;
  double ratio = 0.0;
  double stored_error = 0.0;
  fas::LevelEvaluation eval;
};

std::string toJson(const std::string& original_path, const std::string& asset_path, size_t original_surfels,
                   uint32_t leaf_count, const fas::EvaluateOptions& options, const std::vector<LevelRow>& rows) {
  std::string j = "{\n";
  j += "  \"generator\": " + jsonString(std::string("fas-eval (") + fas::versionString() + ")") + ",\n";
  j += "  \"original\": " + jsonString(original_path) + ",\n";
  j += "  \"asset\": " + jsonString(asset_path) + ",\n";
  j += "  \"original_surfels\": " + std::to_string(original_surfels) + ",\n";
  j += "  \"asset_leaf_count\": " + std::to_string(leaf_count) + ",\n";
  j += "  \"diagonal\": " + num(rows.empty() ? 0.0 : rows[0].eval.set.diagonal) + ",\n";
  j += "  \"units\": {\"geo\": \"fraction of the original's bounding-box diagonal\", \"normal\": \"degrees\", "
       "\"color\": \"sRGB-encoded [0,1], PSNR peak 1, dB\", \"image\": \"sRGB-encoded renders, PSNR dB, SSIM on luma\"},\n";
  j += "  \"options\": {\"render_size\": " + std::to_string(options.render.width) +
       ", \"coverage_samples_per_surfel\": " + std::to_string(options.metrics.coverage_samples_per_surfel) +
       ", \"coverage_normal_tolerance\": " + num(options.metrics.coverage_normal_tolerance) +
       ", \"coverage_max_normal_angle_deg\": " + num(options.metrics.coverage_max_normal_angle_deg) +
       ", \"seed\": " + std::to_string(options.metrics.seed) + ", \"images\": " + (options.images ? "true" : "false") +
       "},\n";
  j += "  \"levels\": [\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const LevelRow& r = rows[i];
    const fas::SurfelSetError& e = r.eval.set;
    j += "    {\"level\": " + std::to_string(r.index) + ", \"ratio\": " + num(r.ratio) +
         ", \"count\": " + std::to_string(e.count) + ", \"stored_geometric_error\": " + num(r.stored_error) +
         ",\n     \"geo_rms\": " + num(e.geo_rms) + ", \"geo_max\": " + num(e.geo_max) + ", \"rev_rms\": " +
         num(e.rev_rms) + ", \"rev_max\": " + num(e.rev_max) + ", \"normal_mean_deg\": " + num(e.normal_mean_deg) +
         ",\n     \"color_rmse\": " + num(e.color_rmse) + ", \"color_psnr\": " + num(e.color_psnr) +
         ", \"coverage\": " + num(e.coverage) + ", \"image_psnr\": " + num(r.eval.image_psnr) +
         ", \"image_ssim\": " + num(r.eval.image_ssim) + ",\n     \"views\": [";
    for (size_t v = 0; v < r.eval.views.size(); ++v) {
      const fas::ViewError& ve = r.eval.views[v];
      j += std::string(v ? ", " : "") + "{\"view\": " + jsonString(ve.view) + ", \"psnr\": " + num(ve.psnr) +
           ", \"ssim\": " + num(ve.ssim) + "}";
    }
    j += std::string("]}") + (i + 1 < rows.size() ? "," : "") + "\n";
  }
  j += "  ]\n}\n";
  return j;
}

fas::ExrImage toExr(const fas::Framebuffer& fb) {
  fas::ExrImage img;
  img.width = fb.width;
  img.height = fb.height;
  const size_t n = size_t(fb.width) * fb.height;
  const char* names[7] = {"R", "G", "B", "Z", "N.X", "N.Y", "N.Z"};
  for (const char* name : names) img.channels.push_back({name, std::vector<float>(n)});
  for (size_t p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k) {
      img.channels[size_t(k)].data[p] = fb.color[3 * p + size_t(k)];
      img.channels[size_t(4 + k)].data[p] = fb.normal[3 * p + size_t(k)];
    }
    img.channels[3].data[p] = fb.depth[p];
  }
  return img;
}

bool pngOf(std::vector<uint8_t>& out, const fas::Framebuffer& fb, std::string& error) {
  std::vector<uint8_t> rgba;
  fas::framebufferToSrgb8(rgba, fb);
  return fas::encodePng(rgba.data(), fb.width, fb.height, 4, out, error);
}

bool buildReport(std::vector<fas::OutputFile>& files, const std::string& dir, const std::string& original_path,
                 const std::string& asset_path, const fas::ReferenceRenders& reference,
                 const std::vector<std::vector<fas::Framebuffer>>& level_frames, const std::vector<LevelRow>& rows,
                 std::string& error) {
  const std::filesystem::path base(dir);
  auto add = [&](const std::string& name, std::vector<uint8_t> bytes) {
    files.push_back({(base / name).string(), std::move(bytes)});
  };
  std::vector<uint8_t> bytes;
  for (size_t v = 0; v < reference.views.size(); ++v) {
    const std::string view = reference.views[v].name;
    if (!pngOf(bytes, reference.frames[v], error)) return false;
    add("original_" + view + ".png", bytes);
    if (!fas::encodeExr(bytes, toExr(reference.frames[v]), "original_" + view + ".exr", error)) return false;
    add("exr/original_" + view + ".exr", bytes);
    for (size_t l = 0; l < level_frames.size(); ++l) {
      const std::string stem = "level" + std::to_string(rows[l].index) + "_" + view;
      if (!pngOf(bytes, level_frames[l][v], error)) return false;
      add(stem + ".png", bytes);
      if (!fas::encodeExr(bytes, toExr(level_frames[l][v]), stem + ".exr", error)) return false;
      add("exr/" + stem + ".exr", bytes);
    }
  }

  // Error against surfel count, log-log.
  std::vector<fas::PlotSeries> series(6);
  series[0].label = "geo rms";
  series[1].label = "geo max";
  series[2].label = "rev rms";
  series[3].label = "color rmse";
  series[4].label = "1 - coverage";
  series[5].label = "1 - ssim";
  for (const LevelRow& r : rows) {
    const double x = double(r.eval.set.count);
    const double ys[6] = {r.eval.set.geo_rms, r.eval.set.geo_max, r.eval.set.rev_rms, r.eval.set.color_rmse,
                          1.0 - r.eval.set.coverage, 1.0 - r.eval.image_ssim};
    for (int s = 0; s < 6; ++s) {
      series[size_t(s)].x.push_back(x);
      // Exact agreement (a full-resolution level) has no place on a log axis; rounding residue
      // such as 1 - SSIM = 1e-14 would only stretch it.
      series[size_t(s)].y.push_back(ys[s] > 1e-10 ? ys[s] : std::nan(""));
    }
  }
  fas::PlotOptions po;
  po.title = "error vs surfel count";
  po.x_label = "surfels (log)";
  po.y_label = "error (log), geo as fraction of diagonal";
  fas::Image plot;
  fas::drawPlot(plot, series, po);
  if (!fas::encodePng(plot.rgba.data(), plot.width, plot.height, 4, bytes, error)) return false;
  add("plot.png", bytes);

  std::string h;
  h += "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>fas-eval report</title>\n"
       "<style>body{font-family:sans-serif;margin:24px}table{border-collapse:collapse}"
       "td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}"
       "img{width:192px;image-rendering:pixelated}.views td{text-align:center}</style></head><body>\n";
  h += "<h1>fas-eval report</h1>\n<p>Original: <code>" + htmlEscape(original_path) + "</code><br>Asset: <code>" +
       htmlEscape(asset_path) + "</code><br>Generator: " + htmlEscape(std::string("fas-eval (") + fas::versionString() + ")") +
       "</p>\n";
  h += "<p>Geometric errors are point-to-disk distances as a fraction of the original's bounding-box diagonal "
       "(" + fixed(rows.empty() ? 0.0 : rows[0].eval.set.diagonal, "%.6g") +
       " model units); color on sRGB-encoded values; image metrics on renders from the canonical views. "
       "Definitions: docs/metrics.md.</p>\n";
  h += "<table>\n<tr><th>level</th><th>ratio</th><th>surfels</th><th>stored error</th><th>geo rms</th><th>geo max</th>"
       "<th>rev rms</th><th>rev max</th><th>normal (deg)</th><th>color rmse</th><th>color PSNR (dB)</th>"
       "<th>coverage</th><th>image PSNR (dB)</th><th>SSIM</th></tr>\n";
  for (const LevelRow& r : rows) {
    const fas::SurfelSetError& e = r.eval.set;
    h += "<tr><td>" + std::to_string(r.index) + "</td><td>" + fixed(r.ratio, "%.4g") + "</td><td>" +
         std::to_string(e.count) + "</td><td>" + fixed(r.stored_error, "%.3g") + "</td><td>" +
         fixed(e.geo_rms, "%.3e") + "</td><td>" + fixed(e.geo_max, "%.3e") + "</td><td>" + fixed(e.rev_rms, "%.3e") +
         "</td><td>" + fixed(e.rev_max, "%.3e") + "</td><td>" + fixed(e.normal_mean_deg, "%.2f") + "</td><td>" +
         fixed(e.color_rmse, "%.4f") + "</td><td>" + fixed(e.color_psnr, "%.2f") + "</td><td>" +
         fixed(e.coverage, "%.4f") + "</td><td>" + fixed(r.eval.image_psnr, "%.2f") + "</td><td>" +
         fixed(r.eval.image_ssim, "%.4f") + "</td></tr>\n";
  }
  h += "</table>\n<h2>Error against surfel count</h2>\n<p><img src=\"plot.png\" style=\"width:760px\"></p>\n";
  h += "<h2>Previews</h2>\n<p>Linear-color renders with depth and normals as OpenEXR in <code>exr/</code>.</p>\n";
  h += "<table class=\"views\">\n<tr><th>view</th><th>original</th>";
  for (const LevelRow& r : rows)
    h += "<th>level " + std::to_string(r.index) + "<br>" + std::to_string(r.eval.set.count) + " surfels</th>";
  h += "</tr>\n";
  for (size_t v = 0; v < reference.views.size(); ++v) {
    const std::string view = reference.views[v].name;
    h += "<tr><td>" + view + "</td><td><img src=\"original_" + view + ".png\"></td>";
    for (const LevelRow& r : rows) {
      std::string caption;
      if (v < r.eval.views.size())
        caption = fixed(r.eval.views[v].psnr, "%.1f") + " dB, SSIM " + fixed(r.eval.views[v].ssim, "%.3f");
      h += "<td><img src=\"level" + std::to_string(r.index) + "_" + view + ".png\"><br>" + caption + "</td>";
    }
    h += "</tr>\n";
  }
  h += "</table>\n</body></html>\n";
  add("report.html", std::vector<uint8_t>(h.begin(), h.end()));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> positional;
  std::string report_dir, json_path, texture;
  bool points = false;
  bool has_viewpoint = false, use_model_viewpoint = true;
  float viewpoint[3] = {0.f, 0.f, 0.f};
  uint32_t normal_neighbors = fas::SurfelizeOptions{}.normal_neighbors;
  bool normal_neighbors_given = false;
  fas::EvaluateOptions options;
  uint32_t size = 256;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "fas-eval: %s needs a value\n", flag);
        std::exit(kExitUsage);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      printUsage(stdout);
      return 0;
    } else if (a == "--report") {
      report_dir = value("--report");
    } else if (a == "--json") {
      json_path = value("--json");
    } else if (a == "--texture") {
      texture = value("--texture");
    } else if (a == "--points") {
      points = true;
    } else if (a == "--normal-neighbors") {
      if (!parseUint(value("--normal-neighbors"), normal_neighbors, 3, 256)) {
        std::fprintf(stderr, "fas-eval: --normal-neighbors must be an integer from 3 to 256\n");
        return kExitUsage;
      }
      normal_neighbors_given = true;
    } else if (a == "--viewpoint") {
      const char* v = value("--viewpoint");
      char tail = 0;
      if (std::strcmp(v, "none") == 0) {
        has_viewpoint = false;
        use_model_viewpoint = false;
        continue;
      }
      if (std::sscanf(v, "%f,%f,%f%c", &viewpoint[0], &viewpoint[1], &viewpoint[2], &tail) != 3 ||
          !std::isfinite(viewpoint[0]) || !std::isfinite(viewpoint[1]) || !std::isfinite(viewpoint[2])) {
        std::fprintf(stderr, "fas-eval: --viewpoint must be three numbers X,Y,Z or 'none'\n");
        return kExitUsage;
      }
      has_viewpoint = true;
    } else if (a == "--no-images") {
      options.images = false;
    } else if (a == "--size") {
      if (!parseUint(value("--size"), size, 16, 4096)) {
        std::fprintf(stderr, "fas-eval: --size must be an integer in [16, 4096]\n");
        return kExitUsage;
      }
    } else if (a == "--samples") {
      if (!parseUint(value("--samples"), options.metrics.coverage_samples_per_surfel, 1, 1024)) {
        std::fprintf(stderr, "fas-eval: --samples must be an integer in [1, 1024]\n");
        return kExitUsage;
      }
    } else if (a == "--threads") {
      if (!parseUint(value("--threads"), options.threads, 0, 1024)) {
        std::fprintf(stderr, "fas-eval: --threads must be an integer in [0, 1024]\n");
        return kExitUsage;
      }
    } else if (a.size() > 1 && a[0] == '-') {
      std::fprintf(stderr, "fas-eval: unknown option %s (see --help)\n", a.c_str());
      return kExitUsage;
    } else {
      positional.push_back(a);
    }
  }
  if (positional.size() != 2) {
    printUsage(stderr);
    return kExitUsage;
  }
  if (!report_dir.empty() && !options.images) {
    std::fprintf(stderr, "fas-eval: --report needs the renders; drop --no-images\n");
    return kExitUsage;
  }
  options.render.width = options.render.height = size;
  options.metrics.threads = options.threads;
  const std::string& original_path = positional[0];
  const std::string& asset_path = positional[1];

  std::string error;
  fas::InputModel model;
  fas::ReadReport read_report;
  fas::ReadOptions read_options;
  read_options.texture_path = texture;
  if (!fas::readModel(original_path, read_options, model, read_report, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return kExitInput;
  }
  fas::SurfelCloud original;
  fas::SurfelizeReport surfelize_report;
  fas::SurfelizeOptions surfelize_options;
  surfelize_options.ignore_triangles = points;
  surfelize_options.has_viewpoint = has_viewpoint;
  surfelize_options.use_model_viewpoint = use_model_viewpoint;
  surfelize_options.normal_neighbors = normal_neighbors;
  surfelize_options.widen_flat_normals = !normal_neighbors_given;
  for (int c = 0; c < 3; ++c) surfelize_options.viewpoint[c] = viewpoint[c];
  surfelize_options.threads = options.threads;
  fas::surfelize(original, surfelize_report, model, surfelize_options);
  if (original.size() == 0) {
    std::fprintf(stderr, "%s: no surfels (empty model)\n", original_path.c_str());
    return kExitInput;
  }

  fas::ReadAsset asset;
  if (!fas::readAsset(asset_path, asset, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return kExitInput;
  }
  if (asset.asset.leaf_count != original.size())
    std::fprintf(stderr,
                 "fas-eval: warning: the asset has %u leaves but the original gives %zu surfels; was it baked "
                 "from this file with the same options?\n",
                 asset.asset.leaf_count, original.size());

  fas::ReferenceRenders reference;
  fas::renderReference(reference, original, options);
  std::vector<LevelRow> rows;
  std::vector<std::vector<fas::Framebuffer>> level_frames;
  for (size_t l = 0; l < asset.level_points.size(); ++l) {
    if (asset.level_points[l].size() == 0) continue;
    LevelRow row;
    row.index = l;
    row.ratio = l < asset.asset.levels.size() ? asset.asset.levels[l].ratio : 0.0;
    row.stored_error = l < asset.asset.levels.size() ? asset.asset.levels[l].geometric_error : 0.0;
    std::vector<fas::Framebuffer> frames;
    fas::evaluateLevel(row.eval, report_dir.empty() ? nullptr : &frames, original, reference, asset.level_points[l],
                       options);
    const fas::SurfelSetError& e = row.eval.set;
    std::fprintf(stderr,
                 "level %zu: %zu surfels  geo rms %.3e max %.3e  rev rms %.3e  normal %.2f deg  color %s  "
                 "coverage %.4f  image %s dB / SSIM %s\n",
                 l, e.count, e.geo_rms, e.geo_max, e.rev_rms, e.normal_mean_deg, fixed(e.color_rmse, "%.4f").c_str(),
                 e.coverage, fixed(row.eval.image_psnr, "%.2f").c_str(), fixed(row.eval.image_ssim, "%.4f").c_str());
    rows.push_back(std::move(row));
    if (!report_dir.empty()) level_frames.push_back(std::move(frames));
  }

  const std::string json =
      toJson(original_path, asset_path, original.size(), asset.asset.leaf_count, options, rows);
  std::vector<fas::OutputFile> files;
  if (!json_path.empty() && json_path != "-") files.push_back({json_path, std::vector<uint8_t>(json.begin(), json.end())});
  if (!report_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(report_dir) / "exr", ec);
    if (ec) {
      std::fprintf(stderr, "%s: cannot create directory (%s)\n", report_dir.c_str(), ec.message().c_str());
      return kExitOutput;
    }
    if (!buildReport(files, report_dir, original_path, asset_path, reference, level_frames, rows, error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return kExitOutput;
    }
  }
  if (!files.empty() && !fas::writeFilesAtomic(files, error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return kExitOutput;
  }
  if (json_path == "-" || (json_path.empty() && report_dir.empty())) std::fwrite(json.data(), 1, json.size(), stdout);
  return 0;
}

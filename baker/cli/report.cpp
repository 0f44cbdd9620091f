#include "report.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "fas/baker/version.h"

namespace fas::cli {

namespace {

using Json = nlohmann::ordered_json;

Json readJson(const std::string& input, const ReadReport& r) {
  Json j = Json::object();
  j["path"] = input;
  j["format"] = r.format;
  j["file_bytes"] = r.file_bytes;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["triangles"] = r.triangles;
  j["attributes"] = r.attributes;
  j["warnings"] = r.warnings;
  return j;
}

Json surfelJson(const SurfelizeReport& s) {
  Json j = Json::object();
  j["surfels"] = s.surfels;
  j["from_mesh"] = s.from_mesh;
  j["degenerate_triangles_skipped"] = s.degenerate_triangles_skipped;
  j["faces_flipped"] = s.faces_flipped;
  j["normals_estimated"] = s.normals_estimated;
  j["normals_reestimated"] = s.normals_reestimated;
  j["normals_degenerate"] = s.normals_degenerate;
  j["normals_exactly_planar"] = s.normals_exactly_planar;
  j["normal_neighbors"] = s.normal_neighbors;
  j["normal_neighbors_max"] = s.normal_neighbors_max;
  j["orientation_components"] = s.orientation_components;
  j["viewpoint_from_model"] = s.viewpoint_from_model;
  j["radii_estimated"] = s.radii_estimated;
  j["radii_reestimated"] = s.radii_reestimated;
  j["color_source"] = s.color_source;
  j["geometry_only"] = s.geometry_only;
  j["bbox_min"] = {s.bbox_min[0], s.bbox_min[1], s.bbox_min[2]};
  j["bbox_max"] = {s.bbox_max[0], s.bbox_max[1], s.bbox_max[2]};
  j["radius"] = {{"min", s.radius_min}, {"mean", s.radius_mean}, {"max", s.radius_max}};
  j["notes"] = s.notes;
  return j;
}

std::string dump(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n"; }


}  // namespace

std::string infoText(const std::string& input, const ReadReport& r, const SurfelizeReport& s) {
  std::string t;
  char line[512];
  auto add = [&](const char* fmt, auto... v) {
    std::snprintf(line, sizeof line, fmt, v...);
    t += line;
  };
  t += input + "\n";
  add("  format        %s, %llu bytes\n", r.format.c_str(), (unsigned long long)r.file_bytes);
  add("  read          %llu vertices, %llu faces, %llu triangles\n", (unsigned long long)r.vertices,
      (unsigned long long)r.faces, (unsigned long long)r.triangles);
  std::string attrs;
  for (const auto& a : r.attributes) attrs += (attrs.empty() ? "" : ", ") + a;
  add("  attributes    %s\n", attrs.empty() ? "(positions only)" : attrs.c_str());
  add("  surfels       %llu (%s)\n", (unsigned long long)s.surfels,
      s.from_mesh ? "4 per triangle" : "one per point");
  if (s.degenerate_triangles_skipped)
    add("  skipped       %llu degenerate triangles\n", (unsigned long long)s.degenerate_triangles_skipped);
  add("  bounding box  [%g, %g, %g] .. [%g, %g, %g]\n", s.bbox_min[0], s.bbox_min[1], s.bbox_min[2], s.bbox_max[0],
      s.bbox_max[1], s.bbox_max[2]);
  add("  normals       %s\n", s.normals_estimated ? "estimated (PCA of nearest neighbors)" : "from the input");
  add("  radii         %s; min %g, mean %g, max %g\n", s.radii_estimated ? "estimated from spacing" : "from the input",
      s.radius_min, s.radius_mean, s.radius_max);
  add("  color         %s%s\n", s.color_source.c_str(), s.geometry_only ? " (geometry only: neutral gray)" : "");
  for (const auto& n : s.notes) t += "  note          " + n + "\n";
  for (const auto& w : r.warnings) t += "  warning       " + w + "\n";
  return t;
}

std::string infoJson(const std::string& input, const ReadReport& r, const SurfelizeReport& s) {
  Json j = Json::object();
  j["input"] = readJson(input, r);
  j["surfelize"] = surfelJson(s);
  return dump(j);
}

std::string bakeReportJson(const ParsedArgs& a, const ReadReport& r, const BakeStats& st, const BakedAsset& asset,
                           const std::vector<OutputFile>& files, const RunTimes& times, uint64_t peak_rss_bytes) {
  Json j = Json::object();
  j["generator"] = std::string("fas-bake ") + versionString();
  j["input"] = readJson(a.input, r);
  j["surfelize"] = surfelJson(st.surfelize);

  const BakeConfig& c = a.config;
  Json o = Json::object();
  o["output"] = a.output;
  o["ratios"] = c.levels.ratios;
  o["alpha"] = c.simplify.alpha;
  o["order"] = c.simplify.order == CollapseOrder::Cost ? "fas" : "random";
  o["seed"] = c.simplify.seed;
  o["cost"] = c.simplify.cost == CostVariant::Robust ? "robust" : "literal";
  o["coverage_guard_deg"] = c.simplify.coverage_guard_deg;
  o["size_guard"] = c.simplify.size_guard;
  o["guard_release"] = c.simplify.guard_release;
  o["guard_release_below"] = c.simplify.guard_release_below;
  o["forced_merge_deg"] = c.simplify.forced_merge_deg;
  o["forced_merge_above"] = c.simplify.forced_merge_above;
  o["early_forced_above"] = c.simplify.early_forced_above;
  o["plane_fit"] = c.simplify.plane_of_disks ? "disks" : "centers";
  o["points"] = c.surfelize.ignore_triangles;
  o["normal_neighbors"] = c.surfelize.widen_flat_normals ? Json("auto") : Json(c.surfelize.normal_neighbors);
  if (c.surfelize.has_viewpoint)
    o["viewpoint"] = std::vector<double>{c.surfelize.viewpoint[0], c.surfelize.viewpoint[1], c.surfelize.viewpoint[2]};
  else if (!c.surfelize.use_model_viewpoint)
    o["viewpoint"] = "none";
  else
    o["viewpoint"] = nullptr;  // the file's, if it records one (surfelize.viewpoint_from_model)
  o["reorder"] = c.reorder == SpatialReorder::Auto ? "auto" : c.reorder == SpatialReorder::Always ? "always" : "never";
  o["threads"] = c.threads;
  o["compress"] = c.compress;
  o["error_tolerance_px"] = c.levels.error_tolerance_px;
  o["reference_viewport_px"] = c.levels.reference_viewport_px;
  j["options"] = o;
  j["order"] = {{"coherence", st.order_coherence}, {"reordered", st.reordered}};

  Json levels = Json::array();
  for (size_t l = 0; l < asset.levels.size(); ++l) {
    const BakedLevel& lv = asset.levels[l];
    Json e = Json::object();
    e["level"] = l;
    e["count"] = lv.nodes.size();
    e["ratio"] = lv.ratio;
    e["target"] = uint64_t(std::llround(lv.ratio * asset.leaf_count));
    e["achieved_ratio"] = asset.leaf_count ? double(lv.nodes.size()) / asset.leaf_count : 0.0;
    e["geometric_error"] = lv.geometric_error;
    e["screen_coverage"] = lv.screen_coverage;
    levels.push_back(e);
  }
  j["levels"] = levels;
  Json h = Json::object();
  h["nodes"] = asset.parent.size();
  h["leaves"] = asset.leaf_count;
  h["roots"] = asset.root_count;
  h["collapses"] = st.simplify.collapses;
  h["forced_merges"] = st.simplify.forced_merges;
  h["narrowed_merges"] = st.simplify.narrowed_merges;
  h["first_forced_live"] = st.simplify.first_forced_live;
  h["early_forced"] = st.simplify.early_forced;
  h["simplifier_peak_working_bytes"] = st.simplify.peak_working_bytes;
  j["hierarchy"] = h;

  Json s = Json::object();
  s["read"] = times.read;
  s["surfelize"] = st.seconds_surfelize;
  s["simplify"] = st.seconds_simplify;
  s["simplify_neighbors"] = st.simplify.seconds_neighbors;
  s["simplify_initial_costs"] = st.simplify.seconds_initial_costs;
  s["simplify_collapse"] = st.simplify.seconds_collapse;
  s["levels"] = st.seconds_levels;
  s["write"] = times.write;
  s["total"] = times.total;
  j["seconds"] = s;
  j["peak_memory_bytes"] = peak_rss_bytes;
  Json out = Json::array();
  uint64_t total = 0;
  for (const auto& f : files) {
    out.push_back({{"path", f.path}, {"bytes", f.size()}});
    total += f.size();
  }
  j["output"] = {{"files", out}, {"total_bytes", total}};
  return dump(j);
}

}  // namespace fas::cli

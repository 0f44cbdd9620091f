// surfelize(): InputModel -> SurfelCloud. Implements the paper's mesh-to-surfel conversion
// (Section 6: "subdividing each triangle into four sub-triangles and placing a surfel at the
// center of each", paper-notes 12 for the radius/normal/color choices) and the point-set path
// (paper-notes 11: estimate missing normals and radii). The formulas are in surfelize.h and
// docs/surfelization.md.

#include "fas/baker/surfelize.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>

#include "fas/baker/knn.h"
#include "fas/baker/normals.h"
#include "fas/baker/radii.h"
#include "fas/baker/texture.h"

namespace fas {
namespace {

// Progress every this many items: a few hundred reports for a million-surfel model.
size_t progressStride(size_t n) { return std::max<size_t>(4096, n / 200); }

// Color sources resolved once per material: which multiplications apply.
struct MaterialView {
  float factor[3] = {1.f, 1.f, 1.f};
  const Image* texture = nullptr;  // valid image or null
};

struct ColorPlan {
  std::vector<MaterialView> materials;  // at least one entry (index 0 is the "no material" default)
  bool vertex_colors = false;
  bool uvs = false;
  bool any_texture = false;  // some material with a valid texture and the model has UVs
  bool any_factor = false;   // some material with a non-white factor
  bool has_color() const { return vertex_colors || any_texture || any_factor; }
};

// `material_count`: how many of the model's materials can be used (point sets use material 0).
ColorPlan planColors(const InputModel& model, size_t material_count, SurfelizeReport& report) {
  ColorPlan plan;
  plan.vertex_colors = model.colors.size() == 3 * model.vertexCount() && !model.colors.empty();
  plan.uvs = model.uvs.size() == 2 * model.vertexCount() && !model.uvs.empty();
  if (!model.colors.empty() && !plan.vertex_colors)
    report.notes.push_back("vertex colors ignored: count does not match the vertices");
  if (!model.uvs.empty() && !plan.uvs)
    report.notes.push_back("uvs ignored: count does not match the vertices");
  material_count = std::min(material_count, model.materials.size());
  plan.materials.resize(std::max<size_t>(1, material_count));
  for (size_t m = 0; m < material_count; ++m) {
    const Material& src = model.materials[m];
    MaterialView& dst = plan.materials[m];
    for (int c = 0; c < 3; ++c) dst.factor[c] = src.base_color_factor[c];
    if (dst.factor[0] != 1.f || dst.factor[1] != 1.f || dst.factor[2] != 1.f) plan.any_factor = true;
    if (src.base_color_image >= 0) {
      const size_t image = size_t(src.base_color_image);
      if (image >= model.images.size() || !textureIsValid(model.images[image])) {
        report.notes.push_back("material " + std::to_string(m) +
                               ": base color texture missing or invalid, ignored");
      } else if (!plan.uvs) {
        report.notes.push_back("material " + std::to_string(m) +
                               ": base color texture ignored: the model has no uvs");
      } else {
        dst.texture = &model.images[image];
        plan.any_texture = true;
      }
    }
  }
  if (plan.vertex_colors && plan.any_texture) report.color_source = "vertex+texture";
  else if (plan.any_texture) report.color_source = "texture";
  else if (plan.vertex_colors) report.color_source = "vertex";
  else if (plan.any_factor) report.color_source = "material";
  else report.color_source = "none";
  return plan;
}

// Color at barycentric weights w over vertices v[0..count) with material `mat`.
void shade(float out[3], const InputModel& model, const ColorPlan& plan, const MaterialView& mat,
           const uint32_t* v, const float* w, int count) {
  float rgb[3] = {1.f, 1.f, 1.f};
  if (plan.vertex_colors) {
    rgb[0] = rgb[1] = rgb[2] = 0.f;
    for (int i = 0; i < count; ++i)
      for (int c = 0; c < 3; ++c) rgb[c] += w[i] * model.colors[3 * size_t(v[i]) + c];
  }
  if (mat.texture) {
    float u = 0.f, t = 0.f;
    for (int i = 0; i < count; ++i) {
      u += w[i] * model.uvs[2 * size_t(v[i])];
      t += w[i] * model.uvs[2 * size_t(v[i]) + 1];
    }
    float tex[3];
    sampleTexture(tex, *mat.texture, u, t);
    for (int c = 0; c < 3; ++c) rgb[c] *= tex[c];
  }
  for (int c = 0; c < 3; ++c) out[c] = std::clamp(rgb[c] * mat.factor[c], 0.f, 1.f);
}

const MaterialView& materialOf(const InputModel& model, const ColorPlan& plan, size_t triangle) {
  assert(model.triangle_materials.empty() || model.triangle_materials.size() == model.triangleCount());
  if (triangle >= model.triangle_materials.size()) return plan.materials[0];
  const uint32_t m = model.triangle_materials[triangle];
  assert(m < plan.materials.size());
  return m < plan.materials.size() ? plan.materials[m] : plan.materials[0];
}

bool validNormal(const float* n) {
  const float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  return std::isfinite(l2) && l2 > 0.f;
}

void surfelizeMesh(SurfelCloud& out, SurfelizeReport& report, const InputModel& model,
                   const ColorPlan& plan, const Context* context) {
  const size_t triangles = model.triangleCount();
  const bool vertex_normals = model.normals.size() == 3 * model.vertexCount();
  const size_t stride = progressStride(triangles);
  out.reserve(4 * triangles);
  // Barycentric weights of the four sub-triangle centroids (order documented in surfelize.h).
  static const float kWeights[4][3] = {{4.f / 6, 1.f / 6, 1.f / 6},
                                       {1.f / 6, 4.f / 6, 1.f / 6},
                                       {1.f / 6, 1.f / 6, 4.f / 6},
                                       {1.f / 3, 1.f / 3, 1.f / 3}};
  for (size_t t = 0; t < triangles; ++t) {
    if (context && t % stride == 0) context->report("surfelize", float(t) / float(triangles));
    const uint32_t* v = &model.triangles[3 * t];
    assert(v[0] < model.vertexCount() && v[1] < model.vertexCount() && v[2] < model.vertexCount());
    double p[3][3];
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) p[i][c] = model.positions[3 * size_t(v[i]) + c];
    // Face normal in double: the cross product of float inputs is then nearly exact, so
    // "zero area" means truly collinear corners (or repeated indices), not float cancellation.
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                   e1[0] * e2[1] - e1[1] * e2[0]};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0.0) || !std::isfinite(len)) {
      ++report.degenerate_triangles_skipped;
      continue;
    }
    for (double& x : n) x /= len;
    if (vertex_normals) {
      double sum[3] = {0, 0, 0};
      for (int i = 0; i < 3; ++i) {
        const float* vn = &model.normals[3 * size_t(v[i])];
        if (!validNormal(vn)) continue;
        const double l = std::sqrt(double(vn[0]) * vn[0] + double(vn[1]) * vn[1] + double(vn[2]) * vn[2]);
        for (int c = 0; c < 3; ++c) sum[c] += vn[c] / l;
      }
      if (n[0] * sum[0] + n[1] * sum[1] + n[2] * sum[2] < 0.0) {
        for (double& x : n) x = -x;
        ++report.faces_flipped;
      }
    }
    // r = 0.5 * max_i |g - v_i| (every sub-triangle is the triangle scaled by 1/2).
    const double g[3] = {(p[0][0] + p[1][0] + p[2][0]) / 3.0, (p[0][1] + p[1][1] + p[2][1]) / 3.0,
                         (p[0][2] + p[1][2] + p[2][2]) / 3.0};
    double r2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double d[3] = {p[i][0] - g[0], p[i][1] - g[1], p[i][2] - g[2]};
      r2 = std::max(r2, d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    // Round up so float rounding of the centroid and radius never opens a gap between disks.
    const float radius = std::nextafter(float(0.5 * std::sqrt(r2)), std::numeric_limits<float>::infinity());
    const MaterialView& mat = materialOf(model, plan, t);
    for (int s = 0; s < 4; ++s) {
      const float* w = kWeights[s];
      for (int c = 0; c < 3; ++c)
        out.positions.push_back(float(w[0] * p[0][c] + w[1] * p[1][c] + w[2] * p[2][c]));
      for (int c = 0; c < 3; ++c) out.normals.push_back(float(n[c]));
      out.radii.push_back(radius);
      float rgb[3] = {kNeutralLinearGray, kNeutralLinearGray, kNeutralLinearGray};
      if (plan.has_color()) shade(rgb, model, plan, mat, v, w, 3);
      out.colors.insert(out.colors.end(), rgb, rgb + 3);
    }
  }
  if (report.degenerate_triangles_skipped > 0)
    report.notes.push_back(std::to_string(report.degenerate_triangles_skipped) +
                           " zero-area triangles skipped");
  if (report.faces_flipped > 0)
    report.notes.push_back(std::to_string(report.faces_flipped) +
                           " face normals flipped to agree with the vertex normals");
}

void surfelizePoints(SurfelCloud& out, SurfelizeReport& report, const InputModel& model,
                     const ColorPlan& plan, const SurfelizeOptions& options,
                     const Context* context) {
  const size_t n = model.vertexCount();
  out.resize(n);
  std::copy(model.positions.begin(), model.positions.begin() + 3 * n, out.positions.begin());

  // Which attributes must be estimated.
  const bool given_normals = model.normals.size() == 3 * n && n > 0;
  const bool given_radii = model.radii.size() == n && n > 0;
  if (!model.normals.empty() && !given_normals)
    report.notes.push_back("normals ignored: count does not match the points");
  if (!model.radii.empty() && !given_radii)
    report.notes.push_back("radii ignored: count does not match the points");
  std::vector<uint8_t> estimate_normal(n, 1), estimate_radius(n, 1);
  uint64_t normals_to_estimate = n, radii_to_estimate = n;
  if (given_normals) {
    normals_to_estimate = 0;
    for (size_t i = 0; i < n; ++i) {
      const float* src = &model.normals[3 * i];
      if (validNormal(src)) {
        const double l = std::sqrt(double(src[0]) * src[0] + double(src[1]) * src[1] + double(src[2]) * src[2]);
        for (int c = 0; c < 3; ++c) out.normals[3 * i + c] = float(src[c] / l);
        estimate_normal[i] = 0;
      } else {
        ++normals_to_estimate;
      }
    }
    report.normals_reestimated = normals_to_estimate;
  }
  if (given_radii) {
    radii_to_estimate = 0;
    for (size_t i = 0; i < n; ++i) {
      const float r = model.radii[i];
      if (std::isfinite(r) && r > 0.f) {
        out.radii[i] = r;
        estimate_radius[i] = 0;
      } else {
        ++radii_to_estimate;
      }
    }
    report.radii_reestimated = radii_to_estimate;
  }

  if (normals_to_estimate > 0 || radii_to_estimate > 0) {
    if (context) context->report("surfelize", 0.05f);
    const uint32_t k = std::max(normals_to_estimate > 0 ? options.normal_neighbors : 0u,
                                radii_to_estimate > 0 ? options.radius_neighbors : 0u);
    std::vector<uint32_t> neighbors;
    std::vector<float> dist2;
    uint32_t row = 0;
    KdTree tree;  // kept for a second query (widen_flat_normals)
    tree.build(out.positions.data(), n);
    if (context) context->report("surfelize", 0.15f);
    row = knnAll(neighbors, radii_to_estimate > 0 ? &dist2 : nullptr, tree, k, options.threads);
    if (context) context->report("surfelize", 0.5f);
    if (radii_to_estimate > 0) {
      report.radii_estimated = true;
      const uint32_t rk = std::min(options.radius_neighbors, row);
      const uint64_t fallback = estimateRadii(out.radii.data(), dist2.data(), n, row, rk,
                                              options.radius_scale, estimate_radius.data());
      char scale[32];
      std::snprintf(scale, sizeof scale, "%.3g", double(options.radius_scale));
      report.notes.push_back(
          (given_radii ? std::to_string(radii_to_estimate) + " invalid radii re-estimated"
                       : std::string("radii estimated from spacing")) +
          " (" + scale + " x distance to neighbor " + std::to_string(rk) + ")");
      if (fallback > 0)
        report.notes.push_back(std::to_string(fallback) + " radii of duplicate points set to the mean radius");
    }
    std::vector<float>().swap(dist2);  // radii done: free before the orientation scratch
    if (context) context->report("surfelize", 0.55f);
    if (normals_to_estimate > 0) {
      report.normals_estimated = true;
      // PCA and orientation use the first normal_neighbors of each row (rows may be longer
      // when radius_neighbors is larger).
      uint32_t nk = std::min(options.normal_neighbors, row);
      report.normals_degenerate = estimateNormals(out.normals.data(), out.positions.data(), n, neighbors.data(),
                                                  row, nk, estimate_normal.data(), &report.normals_exactly_planar,
                                                  options.threads);
      // A quarter or more exactly flat: the points are flat sample for sample. Either they are
      // (a synthetic plane) or their coordinates are quantized, and then those normals are the
      // depth steps' (the office scan: 84% at k = 16, 47% at 48).
      const bool mostly_flat =
          report.normals_exactly_planar >= 100 && 4 * report.normals_exactly_planar >= normals_to_estimate;
      const uint32_t wide = std::min<uint32_t>(3 * options.normal_neighbors, 256);
      if (mostly_flat && options.widen_flat_normals && wide > nk && row < n - 1) {
        const uint64_t flat = report.normals_exactly_planar;
        const uint32_t narrow = nk;
        row = knnAll(neighbors, nullptr, tree, std::max(wide, k), options.threads);
        nk = std::min(wide, row);
        report.normals_degenerate = estimateNormals(out.normals.data(), out.positions.data(), n, neighbors.data(),
                                                    row, nk, estimate_normal.data(), &report.normals_exactly_planar,
                                                    options.threads);
        report.notes.push_back(std::to_string(flat) + " of " + std::to_string(normals_to_estimate) +
                               " estimated normals (k = " + std::to_string(narrow) +
                               ") came from exactly flat neighborhoods, as quantized depth (a depth camera) gives: "
                               "estimated again with k = " + std::to_string(nk));
        // Still a quarter or more flat (the office: 47% at k = 48): every estimated normal again,
        // from 3 x as many neighbors (up to 256), queried one point at a time, so no wider table is
        // kept; the orientation keeps the table's k. All of them, not only the flat ones: mixing
        // neighborhood sizes cost the office's levels 0.7-1.5 dB, and its 1% level twice the
        // geometric error (docs/surfelization.md "Quantized depth").
        uint32_t widest = nk;
        std::vector<uint8_t> redo;
        while (4 * report.normals_exactly_planar >= normals_to_estimate && report.normals_exactly_planar >= 100 &&
               widest < 256 && widest < n - 1) {
          const uint64_t flat_now = report.normals_exactly_planar;
          const uint32_t from = widest;
          widest = std::min<uint32_t>({3 * widest, 256, uint32_t(n - 1)});
          redo = estimate_normal;
          report.normals_exactly_planar = reestimateNormals(out.normals.data(), out.positions.data(), n, tree, widest,
                                                            redo.data(), options.threads);
          report.notes.push_back(std::to_string(flat_now) + " of them still exactly flat at k = " +
                                 std::to_string(from) + ": all estimated again with k = " + std::to_string(widest) +
                                 " (" + std::to_string(report.normals_exactly_planar) + " flat)");
        }
        report.normal_neighbors_max = widest;
      } else if (mostly_flat) {
        report.notes.push_back(std::to_string(report.normals_exactly_planar) + " of " +
                               std::to_string(normals_to_estimate) + " estimated normals (k = " + std::to_string(nk) +
                               ") come from exactly flat neighborhoods; if the points are quantized depth (a depth "
                               "camera), those are the depth steps' normals, not the surface's: a larger "
                               "--normal-neighbors spans several steps");
      }
      report.normal_neighbors = nk;
      report.normal_neighbors_max = std::max(report.normal_neighbors_max, nk);
      tree = KdTree();  // no more queries: free it before the orientation's scratch
      if (context) context->report("surfelize", 0.65f);
      const bool all_free = normals_to_estimate == n;
      // The mask now marks the normals to keep: given ones seed the propagation.
      for (uint8_t& e : estimate_normal) e = uint8_t(e ^ 1u);
      // An explicit viewpoint wins over the file's; use_model_viewpoint = false keeps propagation.
      const bool from_model = !options.has_viewpoint && options.use_model_viewpoint && model.has_viewpoint;
      const float* viewpoint = options.has_viewpoint ? options.viewpoint : from_model ? model.viewpoint : nullptr;
      report.viewpoint_from_model = from_model;
      report.orientation_components = orientNormals(out.normals.data(), out.positions.data(), n, neighbors.data(),
                                                    row, nk, all_free ? nullptr : estimate_normal.data(), viewpoint,
                                                    options.threads);
      std::string note = given_normals ? std::to_string(normals_to_estimate) +
                                             " zero or invalid normals re-estimated"
                                       : std::string("normals estimated");
      note += " (PCA, k = " + std::to_string(report.normal_neighbors_max) + ", oriented ";
      if (from_model) {
        char where[96];
        std::snprintf(where, sizeof where, "towards the file's viewpoint %g, %g, %g)", double(viewpoint[0]),
                      double(viewpoint[1]), double(viewpoint[2]));
        note += where;
      } else if (viewpoint) {
        note += "towards the viewpoint)";
      } else if (!all_free) {
        note += "from the given normals)";
      } else {
        note += "outward, " + std::to_string(report.orientation_components) + " components" +
                (nk != report.normal_neighbors_max ? " of the " + std::to_string(nk) + "-neighbor graph)" : ")");
      }
      report.notes.push_back(note);
      if (report.normals_degenerate > 0)
        report.notes.push_back(std::to_string(report.normals_degenerate) +
                               " normals without a plane among their neighbors (coincident points) set to +z");
    }
    if (context) context->report("surfelize", 0.95f);
  }

  for (size_t i = 0; i < n; ++i) {
    float rgb[3] = {kNeutralLinearGray, kNeutralLinearGray, kNeutralLinearGray};
    const uint32_t v = uint32_t(i);
    const float w = 1.f;
    if (plan.has_color()) shade(rgb, model, plan, plan.materials[0], &v, &w, 1);
    for (int c = 0; c < 3; ++c) out.colors[3 * i + c] = rgb[c];
  }
}

}  // namespace

void surfelize(SurfelCloud& out, SurfelizeReport& report, const InputModel& model,
               const SurfelizeOptions& options, const Context* context) {
  assert(model.positions.size() % 3 == 0 && model.triangles.size() % 3 == 0);
  assert(options.normal_neighbors >= 3 && options.radius_neighbors >= 1 && options.radius_scale > 0.f);
  assert(std::all_of(model.positions.begin(), model.positions.end(),
                     [](float x) { return std::isfinite(x); }));
  out = SurfelCloud();
  report = SurfelizeReport();
  report.input_vertices = model.vertexCount();
  report.input_triangles = model.triangleCount();
  report.from_mesh = model.isMesh() && !options.ignore_triangles;
  const ColorPlan plan = planColors(model, report.from_mesh ? model.materials.size() : 1, report);
  if (report.from_mesh) {
    surfelizeMesh(out, report, model, plan, context);
  } else {
    if (model.isMesh()) report.notes.push_back("triangles ignored: surfelized as a point set");
    surfelizePoints(out, report, model, plan, options, context);
  }
  out.has_color = plan.has_color();
  report.geometry_only = !out.has_color;
  if (report.geometry_only) report.notes.push_back("no color in the input: neutral gray, geometry only");
  report.surfels = out.size();

  if (out.size() > 0) {
    float lo[3], hi[3];
    for (int c = 0; c < 3; ++c) lo[c] = hi[c] = out.positions[size_t(c)];
    double sum = 0.0;
    float rmin = out.radii[0], rmax = out.radii[0];
    for (size_t i = 0; i < out.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], out.positions[3 * i + c]);
        hi[c] = std::max(hi[c], out.positions[3 * i + c]);
      }
      rmin = std::min(rmin, out.radii[i]);
      rmax = std::max(rmax, out.radii[i]);
      sum += out.radii[i];
    }
    for (int c = 0; c < 3; ++c) {
      report.bbox_min[c] = lo[c];
      report.bbox_max[c] = hi[c];
    }
    report.radius_min = rmin;
    report.radius_max = rmax;
    report.radius_mean = float(sum / double(out.size()));
  }
  if (context) context->report("surfelize", 1.f);
}

}  // namespace fas

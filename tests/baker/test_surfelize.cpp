#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "common/data.h"
#include "common/synthetic.h"
#include "fas/baker/surfelize.h"
#include "fas/data/color.h"

namespace {

using fas::test::Rng;

// Random triangles of every shape (acute, obtuse, slivers) in a unit box, each with its own
// three vertices, plus per-vertex colors.
fas::InputModel makeTriangleSoup(int triangles, uint64_t seed) {
  fas::InputModel m;
  Rng rng(seed);
  for (int t = 0; t < triangles; ++t) {
    for (int v = 0; v < 3; ++v) {
      for (int c = 0; c < 3; ++c) m.positions.push_back(rng.uniform(-1.f, 1.f));
      for (int c = 0; c < 3; ++c) m.colors.push_back(rng.uniform());
      m.triangles.push_back(uint32_t(3 * t + v));
    }
  }
  return m;
}

// A regular tetrahedron, wound counter-clockwise seen from outside.
fas::InputModel makeTetrahedron() {
  fas::InputModel m;
  m.positions = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
  m.triangles = {0, 1, 3, 0, 2, 1, 0, 3, 2, 1, 2, 3};
  return m;
}

double dot(const float* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

TEST_CASE("surfelize") {
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;
  const fas::SurfelizeOptions options;

  SECTION("a mesh gives four surfels per triangle") {
    const fas::InputModel m = makeTriangleSoup(50, 1);
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.size() == 200);
    REQUIRE(cloud.positions.size() == 600);
    REQUIRE(cloud.normals.size() == 600);
    REQUIRE(cloud.colors.size() == 600);
    REQUIRE(report.surfels == 200);
    REQUIRE(report.from_mesh);
    REQUIRE(report.input_triangles == 50);
    REQUIRE(report.degenerate_triangles_skipped == 0);
    REQUIRE_FALSE(report.normals_estimated);
    REQUIRE_FALSE(report.radii_estimated);
  }

  SECTION("the disks of a triangle's four surfels cover the triangle") {
    const fas::InputModel m = makeTriangleSoup(300, 2);
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.size() == 1200);
    Rng rng(77);
    size_t uncovered = 0, samples = 0;
    for (size_t t = 0; t < 300; ++t) {
      const float* a = &m.positions[9 * t];
      const float* b = a + 3;
      const float* c = a + 6;
      for (int s = 0; s < 200; ++s) {
        // Uniform on the triangle; every tenth sample on an edge or corner, the hardest places.
        double u = rng.uniform(), v = rng.uniform();
        if (u + v > 1.0) {
          u = 1.0 - u;
          v = 1.0 - v;
        }
        if (s % 10 == 0) v = 0.0;
        if (s % 50 == 0) u = 1.0;
        double q[3];
        for (int k = 0; k < 3; ++k) q[k] = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]);
        bool covered = false;
        for (size_t i = 4 * t; i < 4 * t + 4 && !covered; ++i) {
          const double d[3] = {q[0] - cloud.positions[3 * i], q[1] - cloud.positions[3 * i + 1],
                               q[2] - cloud.positions[3 * i + 2]};
          const double h = dot(&cloud.normals[3 * i], d);
          const double in_plane2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - h * h;
          const double r = cloud.radii[i];
          covered = std::fabs(h) <= 1e-5 && in_plane2 <= r * r * (1.0 + 1e-6);
        }
        ++samples;
        if (!covered) ++uncovered;
      }
    }
    REQUIRE(samples == 60000);
    REQUIRE(uncovered == 0);
  }

  SECTION("the mesh surfel radius is half the largest centroid-to-corner distance") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 4, 0, 0, 0, 2, 0};
    m.triangles = {0, 1, 2};
    fas::surfelize(cloud, report, m, options);
    // Centroid (4/3, 2/3); the farthest corner is (4, 0): |(8/3, -2/3)| = sqrt(68) / 3.
    const double expected = 0.5 * std::sqrt(68.0) / 3.0;
    for (size_t i = 0; i < 4; ++i) REQUIRE(cloud.radii[i] == Approx(expected).epsilon(1e-6));
    // Sub-triangle centroids: (4a + b + c) / 6 etc. and the triangle's centroid.
    REQUIRE(cloud.positions[0] == Approx(4.0 / 6.0));
    REQUIRE(cloud.positions[1] == Approx(2.0 / 6.0));
    REQUIRE(cloud.positions[3] == Approx(16.0 / 6.0));
    REQUIRE(cloud.positions[4] == Approx(2.0 / 6.0));
    REQUIRE(cloud.positions[6] == Approx(4.0 / 6.0));
    REQUIRE(cloud.positions[7] == Approx(8.0 / 6.0));
    REQUIRE(cloud.positions[9] == Approx(4.0 / 3.0));
    REQUIRE(cloud.positions[10] == Approx(2.0 / 3.0));
  }

  SECTION("mesh surfel normals are the face normals from the winding") {
    const fas::InputModel m = makeTriangleSoup(100, 3);
    fas::surfelize(cloud, report, m, options);
    for (size_t t = 0; t < 100; ++t) {
      const float* a = &m.positions[9 * t];
      const double e1[3] = {double(a[3]) - a[0], double(a[4]) - a[1], double(a[5]) - a[2]};
      const double e2[3] = {double(a[6]) - a[0], double(a[7]) - a[1], double(a[8]) - a[2]};
      double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                     e1[0] * e2[1] - e1[1] * e2[0]};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (size_t i = 4 * t; i < 4 * t + 4; ++i)
        for (int c = 0; c < 3; ++c) REQUIRE(cloud.normals[3 * i + c] == Approx(n[c] / len).margin(1e-6));
    }
  }

  SECTION("a closed mesh's face normals point outward") {
    fas::surfelize(cloud, report, makeTetrahedron(), options);
    REQUIRE(cloud.size() == 16);
    for (size_t i = 0; i < 16; ++i) {
      const double p[3] = {cloud.positions[3 * i], cloud.positions[3 * i + 1], cloud.positions[3 * i + 2]};
      REQUIRE(dot(&cloud.normals[3 * i], p) > 0.0);
    }
  }

  SECTION("a face whose winding disagrees with its vertex normals is flipped") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
    m.triangles = {0, 1, 2, 3, 5, 4};  // first: +z winding; second: -z winding
    m.normals = {0, 0, 1, 0, 0, 2, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 0};  // unnormalized, one zero
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.size() == 8);
    for (size_t i = 0; i < 8; ++i) REQUIRE(cloud.normals[3 * i + 2] == Approx(1.0));
    REQUIRE(report.faces_flipped == 1);
  }

  SECTION("vertex colors are interpolated at the sub-triangle centroids") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    m.triangles = {0, 1, 2};
    m.colors = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.has_color);
    REQUIRE(report.color_source == "vertex");
    REQUIRE_FALSE(report.geometry_only);
    const float expected[4][3] = {{4.f / 6, 1.f / 6, 1.f / 6},
                                  {1.f / 6, 4.f / 6, 1.f / 6},
                                  {1.f / 6, 1.f / 6, 4.f / 6},
                                  {1.f / 3, 1.f / 3, 1.f / 3}};
    for (size_t i = 0; i < 4; ++i)
      for (int c = 0; c < 3; ++c) REQUIRE(cloud.colors[3 * i + c] == Approx(expected[i][c]).margin(1e-6));
  }

  SECTION("the base color factor multiplies vertex colors") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    m.triangles = {0, 1, 2};
    m.colors = {0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
    m.materials.resize(1);
    m.materials[0].base_color_factor[0] = 0.5f;
    m.materials[0].base_color_factor[2] = 0.f;
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.colors[0] == Approx(0.25f));
    REQUIRE(cloud.colors[1] == Approx(0.5f));
    REQUIRE(cloud.colors[2] == Approx(0.f));
  }

  SECTION("each triangle takes its own material") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    m.triangles = {0, 1, 2, 0, 1, 2};
    m.triangle_materials = {1, 0};
    m.materials.resize(2);
    m.materials[1].base_color_factor[0] = 0.25f;
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.size() == 8);
    REQUIRE(report.color_source == "material");
    REQUIRE(cloud.has_color);
    REQUIRE(cloud.colors[0] == Approx(0.25f));
    REQUIRE(cloud.colors[3 * 4] == Approx(1.f));
  }

  SECTION("point colors pass through; a point set without color is geometry only") {
    const fas::SurfelCloud grid = fas::test::makePlaneGrid(6, 6, 0.1f, 0.075f);
    fas::InputModel m;
    m.positions = grid.positions;
    m.normals = grid.normals;
    m.radii = grid.radii;
    fas::surfelize(cloud, report, m, options);
    REQUIRE_FALSE(report.from_mesh);
    REQUIRE(report.geometry_only);
    REQUIRE_FALSE(cloud.has_color);
    REQUIRE(cloud.colors[7] == fas::kNeutralLinearGray);
    REQUIRE(cloud.positions == grid.positions);
    REQUIRE(cloud.radii == grid.radii);
    for (size_t i = 0; i < m.vertexCount(); ++i) m.colors.insert(m.colors.end(), {0.1f * float(i % 10), 0.5f, 1.f});
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.has_color);
    REQUIRE(report.color_source == "vertex");
    REQUIRE(cloud.colors == m.colors);
  }

  SECTION("zero-area triangles are skipped and counted") {
    fas::InputModel m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0};
    m.triangles = {0, 1, 2, 0, 0, 1, 0, 1, 3, 2, 2, 2};  // good, repeated index, collinear, point
    fas::surfelize(cloud, report, m, options);
    REQUIRE(cloud.size() == 4);
    REQUIRE(report.degenerate_triangles_skipped == 3);
    REQUIRE(report.surfels == 4);
  }

  SECTION("geometry-only input gets neutral gray and has_color false") {
    fas::surfelize(cloud, report, makeTetrahedron(), options);
    REQUIRE_FALSE(cloud.has_color);
    REQUIRE(report.geometry_only);
    REQUIRE(report.color_source == "none");
    for (float c : cloud.colors) REQUIRE(c == fas::kNeutralLinearGray);
  }

  SECTION("the report gives the bounding box and radius statistics") {
    fas::surfelize(cloud, report, makeTetrahedron(), options);
    for (int c = 0; c < 3; ++c) {
      REQUIRE(report.bbox_min[c] >= -1.f);
      REQUIRE(report.bbox_max[c] <= 1.f);
      REQUIRE(report.bbox_max[c] > report.bbox_min[c]);
    }
    REQUIRE(report.radius_min > 0.f);
    REQUIRE(report.radius_min <= report.radius_mean);
    REQUIRE(report.radius_mean <= report.radius_max);
  }

  SECTION("progress is reported from 0 to 1") {
    fas::Context context;
    float last = -1.f;
    int calls = 0;
    bool monotonic = true;
    context.progress = [&](const char*, float f) {
      monotonic = monotonic && f >= last;
      last = f;
      ++calls;
    };
    fas::surfelize(cloud, report, makeTriangleSoup(20, 4), options, &context);
    REQUIRE(calls >= 2);
    REQUIRE(monotonic);
    REQUIRE(last == 1.f);
  }
}

#include "fas/baker/knn.h"
#include "fas/formats/ply.h"

namespace {

// Share of k-NN pairs (i, j) whose normals agree in sign (n_i . n_j > 0).
double signAgreement(const fas::SurfelCloud& cloud, uint32_t k) {
  fas::KdTree tree;
  tree.build(cloud.positions.data(), cloud.size());
  std::vector<uint32_t> nbr;
  const uint32_t row = fas::knnAll(nbr, nullptr, tree, k);
  size_t agree = 0;
  for (size_t i = 0; i < cloud.size(); ++i)
    for (uint32_t j = 0; j < row; ++j) {
      const float* a = &cloud.normals[3 * i];
      const float* b = &cloud.normals[3 * size_t(nbr[i * row + j])];
      if (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] > 0.f) ++agree;
    }
  return double(agree) / double(cloud.size() * row);
}

}  // namespace

TEST_CASE("surfelize real models") {
  fas::InputModel model;
  fas::ReadReport read;
  std::string error;
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;

  SECTION("the bunny mesh gives four surfels per triangle, covering and outward") {
    FAS_REQUIRE_DATA("bunny/bun_zipper.ply");
    REQUIRE(fas::readPly(fas::test::dataPath("bunny/bun_zipper.ply"), model, read, error));
    REQUIRE(model.triangleCount() == 69451);
    fas::surfelize(cloud, report, model, fas::SurfelizeOptions());
    REQUIRE(report.degenerate_triangles_skipped == 0);
    REQUIRE(cloud.size() == 4 * 69451);
    REQUIRE(report.geometry_only);
    REQUIRE(report.radius_min > 0.f);
    // The bunny's surfaces are consistently wound: neighboring surfels agree in sign.
    REQUIRE(signAgreement(cloud, 8) > 0.99);
  }

  SECTION("the bunny's vertices as a point set get normals agreeing with the mesh's") {
    FAS_REQUIRE_DATA("bunny/bun_zipper.ply");
    REQUIRE(fas::readPly(fas::test::dataPath("bunny/bun_zipper.ply"), model, read, error));
    // Reference: area-weighted vertex normals from the consistently wound mesh.
    std::vector<double> ref(model.positions.size(), 0.0);
    for (size_t t = 0; t < model.triangleCount(); ++t) {
      const uint32_t* v = &model.triangles[3 * t];
      const float* a = &model.positions[3 * size_t(v[0])];
      const float* b = &model.positions[3 * size_t(v[1])];
      const float* c = &model.positions[3 * size_t(v[2])];
      const double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
      const double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) ref[3 * size_t(v[i]) + size_t(k)] += n[k];
    }
    fas::SurfelizeOptions options;
    options.ignore_triangles = true;
    fas::surfelize(cloud, report, model, options);
    REQUIRE(cloud.size() == model.vertexCount());
    REQUIRE(report.normals_estimated);
    size_t referenced = 0, agree = 0;
    for (size_t i = 0; i < cloud.size(); ++i) {
      const double d = dot(&cloud.normals[3 * i], &ref[3 * i]);
      if (ref[3 * i] == 0.0 && ref[3 * i + 1] == 0.0 && ref[3 * i + 2] == 0.0) continue;  // unused vertex
      ++referenced;
      if (d > 0.0) ++agree;
    }
    CAPTURE(referenced, agree);
    REQUIRE(double(agree) > 0.99 * double(referenced));
  }

  SECTION("the office scan's estimated normals are consistent and face the sensor") {
    FAS_REQUIRE_DATA("pcl_office1/office1.ply");
    REQUIRE(fas::readPly(fas::test::dataPath("pcl_office1/office1.ply"), model, read, error));
    REQUIRE(model.vertexCount() == 254456);
    fas::SurfelizeOptions options;
    options.has_viewpoint = true;  // a Kinect frame: the sensor sits at the origin
    fas::surfelize(cloud, report, model, options);
    REQUIRE(report.normals_estimated);
    REQUIRE(report.radii_estimated);
    REQUIRE(report.color_source == "vertex");
    REQUIRE(cloud.size() == 254456);
    const double agree_view = signAgreement(cloud, 8);
    CAPTURE(agree_view);
    REQUIRE(agree_view > 0.95);
    size_t away_from_sensor = 0;
    for (size_t i = 0; i < cloud.size(); ++i) {
      const float* p = &cloud.positions[3 * i];
      const float* n = &cloud.normals[3 * i];
      if (p[0] * n[0] + p[1] * n[1] + p[2] * n[2] > 0.f) ++away_from_sensor;
    }
    REQUIRE(away_from_sensor == 0);
    // Its depth steps leave most 16-point neighborhoods exactly flat (docs/surfelization.md
    // "Quantized depth", 84%), and 47% of the 48-point ones: the normals come from 144
    // neighbors (16% flat), their orientation from the 48-neighbor graph.
    REQUIRE(report.normal_neighbors == 48);
    REQUIRE(report.normal_neighbors_max == 144);
    REQUIRE(report.normals_exactly_planar < cloud.size() / 4);
    fas::SurfelizeOptions narrow = options;
    narrow.widen_flat_normals = false;
    fas::SurfelCloud narrow_cloud;
    fas::SurfelizeReport narrow_report;
    fas::surfelize(narrow_cloud, narrow_report, model, narrow);
    REQUIRE(narrow_report.normal_neighbors == 16);
    REQUIRE(narrow_report.normal_neighbors_max == 16);
    REQUIRE(narrow_report.normals_exactly_planar > cloud.size() * 8 / 10);
    REQUIRE(narrow_cloud.radii == cloud.radii);
    // Without the viewpoint the propagation alone must still be consistent.
    fas::surfelize(cloud, report, model, fas::SurfelizeOptions());
    const double agree_mst = signAgreement(cloud, 8);
    CAPTURE(agree_mst, report.orientation_components);
    REQUIRE(agree_mst > 0.95);
  }
}

TEST_CASE("surfelize orients towards the file's viewpoint unless the options say otherwise") {
  // A tilted, slightly noisy plane of points, as a depth frame would give (no normals).
  fas::InputModel model;
  Rng rng(5);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
      model.positions.insert(model.positions.end(),
                             {0.1f * float(x), 0.1f * float(y), 0.03f * float(x) + rng.uniform(-0.002f, 0.002f)});
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;
  auto facing = [&](float side) {  // normals with sign(n.z) == side
    size_t k = 0;
    for (size_t i = 0; i < cloud.size(); ++i) k += (cloud.normals[3 * i + 2] * side > 0.f);
    return k;
  };
  fas::surfelize(cloud, report, model, fas::SurfelizeOptions());
  REQUIRE_FALSE(report.viewpoint_from_model);
  const float propagated = cloud.normals[2] > 0.f ? 1.f : -1.f;
  REQUIRE(facing(propagated) == cloud.size());
  const std::vector<float> propagated_normals = cloud.normals;

  // The file puts the sensor on the other side: every normal turns to it.
  model.has_viewpoint = true;
  model.viewpoint[0] = model.viewpoint[1] = 1.f;
  model.viewpoint[2] = -5.f * propagated;
  fas::surfelize(cloud, report, model, fas::SurfelizeOptions());
  CHECK(report.viewpoint_from_model);
  CHECK(facing(-propagated) == cloud.size());
  CHECK(std::any_of(report.notes.begin(), report.notes.end(), [](const std::string& note) {
    return note.find("oriented towards the file's viewpoint 1, 1, ") != std::string::npos;
  }));

  SECTION("use_model_viewpoint = false: propagation, as without one") {
    fas::SurfelizeOptions options;
    options.use_model_viewpoint = false;
    fas::surfelize(cloud, report, model, options);
    CHECK_FALSE(report.viewpoint_from_model);
    CHECK(cloud.normals == propagated_normals);
  }
  SECTION("an explicit viewpoint wins over the file's") {
    fas::SurfelizeOptions options;
    options.has_viewpoint = true;
    options.viewpoint[2] = 5.f * propagated;
    fas::surfelize(cloud, report, model, options);
    CHECK_FALSE(report.viewpoint_from_model);
    CHECK(facing(propagated) == cloud.size());
  }
}

// Tests of the preview splat renderer and the image-space metrics.

#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "common/synthetic.h"
#include "fas/baker/render.h"

namespace {

fas::RenderView frontView(float distance) {
  fas::RenderView v;
  v.name = "front";
  v.eye[2] = distance;
  v.fov_y_deg = 40.f;
  v.scene_radius = 1.f;
  return v;
}

}  // namespace

TEST_CASE("renderSurfels", "[render]") {
  SECTION("a single disk facing the camera covers pi r^2 pixels") {
    fas::SurfelCloud s;
    fas::test::pushSurfel(s, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f, 0.5f, 0.25f, 0.125f);
    fas::Framebuffer fb;
    fas::RenderOptions options;
    options.width = options.height = 256;
    fas::renderSurfels(fb, s, frontView(10.f), options);
    // Radius in pixels: (r / distance) / tan(fov / 2) * height / 2.
    const double r_px = (1.0 / 10.0) / std::tan(20.0 * 3.14159265358979 / 180.0) * 128.0;
    const double expected = 3.14159265358979 * r_px * r_px;
    CHECK(double(fb.coveredPixels()) == Approx(expected).epsilon(0.02));
    // The center pixel sees the disk at depth 10, normal +z, albedo times full headlight.
    const size_t center = 128 * 256 + 128;
    CHECK(fb.depth[center] == Approx(10.f).epsilon(1e-5));
    CHECK(fb.normal[3 * center + 2] == Approx(1.f));
    CHECK(fb.color[3 * center + 0] == Approx(0.5f).epsilon(1e-3));
    CHECK(fb.color[3 * center + 2] == Approx(0.125f).epsilon(1e-3));
    // A corner pixel is background.
    CHECK(std::isinf(fb.depth[0]));
    CHECK(fb.color[0] == options.background[0]);
  }

  SECTION("a disk tilted by 60 degrees covers half the pixels") {
    fas::SurfelCloud s;
    fas::test::pushSurfel(s, 0.f, 0.f, 0.f, 0.f, std::sin(3.14159265f / 3.f), 0.5f, 1.f);
    fas::Framebuffer fb;
    fas::renderSurfels(fb, s, frontView(20.f));
    const double r_px = (1.0 / 20.0) / std::tan(20.0 * 3.14159265358979 / 180.0) * 128.0;
    CHECK(double(fb.coveredPixels()) == Approx(0.5 * 3.14159265358979 * r_px * r_px).epsilon(0.04));
  }

  SECTION("a disk behind another is hidden and a back-facing disk is culled") {
    fas::SurfelCloud s;
    fas::test::pushSurfel(s, 0.f, 0.f, 0.f, 0.f, 0.f, 1.f, 1.f, 1.f, 0.f, 0.f);   // red, front
    fas::test::pushSurfel(s, 0.f, 0.f, -1.f, 0.f, 0.f, 1.f, 2.f, 0.f, 1.f, 0.f);  // green, behind, larger
    fas::Framebuffer fb;
    fas::renderSurfels(fb, s, frontView(10.f));
    const size_t center = 128 * 256 + 128;
    CHECK(fb.color[3 * center + 0] > 0.9f);
    CHECK(fb.color[3 * center + 1] == 0.f);
    CHECK(fb.depth[center] == Approx(10.f));
    fas::SurfelCloud back;
    fas::test::pushSurfel(back, 0.f, 0.f, 0.f, 0.f, 0.f, -1.f, 1.f);
    fas::renderSurfels(fb, back, frontView(10.f));
    CHECK(fb.coveredPixels() == 0);
  }

  SECTION("output is deterministic") {
    const fas::SurfelCloud s = fas::test::makeTorus(120, 40, 1.f, 0.3f);
    float c[3], r;
    fas::boundingSphere(c, r, s);
    std::vector<fas::RenderView> views;
    fas::canonicalViews(views, c, r);
    fas::Framebuffer a, b;
    fas::renderSurfels(a, s, views[6], {});
    fas::renderSurfels(b, s, views[6], {});
    CHECK(a.color == b.color);
    CHECK(a.normal == b.normal);
    CHECK(a.coveredPixels() == b.coveredPixels());
    CHECK(a.coveredPixels() > 1000);
  }
}

TEST_CASE("canonicalViews", "[render]") {
  SECTION("eight views frame the bounding sphere") {
    const fas::SurfelCloud s = fas::test::makeSphere(4000, 2.f);
    float c[3], r;
    fas::boundingSphere(c, r, s);
    CHECK(r == Approx(2.f).epsilon(0.05));
    std::vector<fas::RenderView> views;
    REQUIRE(fas::canonicalViews(views, c, r) == 8);
    for (const fas::RenderView& v : views) {
      fas::Framebuffer fb;
      fas::renderSurfels(fb, s, v, {});
      // The sphere fills the view vertically but never leaves it: no border pixel covered on
      // the left/right columns, something covered near the middle of the top half.
      size_t border = 0;
      for (uint32_t y = 0; y < fb.height; ++y)
        border += std::isfinite(fb.depth[y * fb.width]) + std::isfinite(fb.depth[y * fb.width + fb.width - 1]);
      CHECK(border == 0);
      CHECK(fb.coveredPixels() > fb.width * fb.height / 3);
    }
  }
}

TEST_CASE("imagePsnr and imageSsim", "[render]") {
  const fas::SurfelCloud s = fas::test::makeSphere(3000, 1.f);
  float c[3], r;
  fas::boundingSphere(c, r, s);
  std::vector<fas::RenderView> views;
  fas::canonicalViews(views, c, r);
  fas::Framebuffer a, b;
  fas::renderSurfels(a, s, views[0], {});

  SECTION("identical images give infinite PSNR and SSIM 1") {
    CHECK(std::isinf(fas::imagePsnr(a, a)));
    CHECK(fas::imageSsim(a, a) == Approx(1.0));
  }

  SECTION("a coarser set scores lower than the same set") {
    const fas::SurfelCloud coarse = fas::test::makeSphere(300, 1.f);
    fas::renderSurfels(b, coarse, views[0], {});
    const double psnr = fas::imagePsnr(a, b);
    CHECK(std::isfinite(psnr));
    CHECK(psnr > 10.0);
    const double ssim = fas::imageSsim(a, b);
    CHECK(ssim < 1.0);
    CHECK(ssim > 0.3);
  }

  SECTION("a uniform color offset gives the expected PSNR") {
    b = a;
    for (float& v : a.color) v = 0.1328683f;    // linear value of sRGB 0.4
    for (float& v : b.color) v = 0.2140411f;    // linear value of sRGB 0.5
    CHECK(fas::imagePsnr(a, b) == Approx(20.0).margin(0.01));
  }
}

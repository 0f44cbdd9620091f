// Tests of evaluateLevel: metrics and image error together, thread-count independence.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "common/synthetic.h"
#include "fas/baker/evaluate.h"

TEST_CASE("evaluateLevel", "[evaluate]") {
  const fas::SurfelCloud original = fas::test::makeTorus(200, 70, 1.f, 0.3f);
  fas::EvaluateOptions options;
  options.render.width = options.render.height = 96;
  fas::ReferenceRenders reference;
  fas::renderReference(reference, original, options);
  REQUIRE(reference.frames.size() == 8);

  SECTION("the original against itself has no error in any view") {
    fas::LevelEvaluation e;
    fas::evaluateLevel(e, nullptr, original, reference, original, options);
    CHECK(e.set.geo_max == 0.0);
    CHECK(std::isinf(e.image_psnr));
    CHECK(e.image_ssim == Approx(1.0));
    CHECK(e.views.size() == 8);
  }

  SECTION("a coarser set has finite image error and the result does not depend on threads") {
    const fas::SurfelCloud coarse = fas::test::makeTorus(60, 20, 1.f, 0.3f);
    fas::EvaluateOptions one = options, two = options;
    one.threads = 1;
    two.threads = 2;
    fas::LevelEvaluation a, b;
    std::vector<fas::Framebuffer> fa, fb;
    fas::evaluateLevel(a, &fa, original, reference, coarse, one);
    fas::evaluateLevel(b, &fb, original, reference, coarse, two);
    CHECK(std::isfinite(a.image_psnr));
    CHECK(a.image_psnr > 15.0);
    CHECK(a.image_ssim < 1.0);
    CHECK(a.image_psnr == b.image_psnr);
    CHECK(a.image_ssim == b.image_ssim);
    CHECK(std::memcmp(&a.set, &b.set, sizeof(a.set)) == 0);
    REQUIRE(fa.size() == 8);
    CHECK(fa[3].color == fb[3].color);
  }
}

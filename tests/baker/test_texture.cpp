#include <catch2/catch.hpp>

#include "fas/baker/surfelize.h"
#include "fas/baker/texture.h"
#include "fas/data/color.h"

namespace {

// 4x4 texture, texel (x, y) = sRGB bytes (40 + 60 x, 30 + 70 y, 10 * (x + 4 y)).
fas::Image makeImage() {
  fas::Image img;
  img.width = 4;
  img.height = 4;
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      img.rgba.push_back(uint8_t(40 + 60 * x));
      img.rgba.push_back(uint8_t(30 + 70 * y));
      img.rgba.push_back(uint8_t(10 * (x + 4 * y)));
      img.rgba.push_back(255);
    }
  return img;
}

float texel(const fas::Image& img, uint32_t x, uint32_t y, int c) {
  return fas::srgbByteToLinear(img.rgba[(y * img.width + x) * 4 + uint32_t(c)]);
}

}  // namespace

TEST_CASE("sampleTexture") {
  const fas::Image img = makeImage();
  float rgb[3];

  SECTION("a texel center returns that texel in linear") {
    for (uint32_t y = 0; y < 4; ++y)
      for (uint32_t x = 0; x < 4; ++x) {
        fas::sampleTexture(rgb, img, (x + 0.5f) / 4.f, (y + 0.5f) / 4.f);
        for (int c = 0; c < 3; ++c) REQUIRE(rgb[c] == Approx(texel(img, x, y, c)).margin(1e-6));
      }
  }

  SECTION("between texel centers the linear values are interpolated") {
    // Halfway between texels (1, 2) and (2, 2), a quarter down towards row 3.
    fas::sampleTexture(rgb, img, 2.f / 4.f, 2.75f / 4.f);
    for (int c = 0; c < 3; ++c) {
      const float top = 0.5f * (texel(img, 1, 2, c) + texel(img, 2, 2, c));
      const float bottom = 0.5f * (texel(img, 1, 3, c) + texel(img, 2, 3, c));
      REQUIRE(rgb[c] == Approx(0.75f * top + 0.25f * bottom).margin(1e-6));
    }
  }

  SECTION("REPEAT wraps integer offsets and negative coordinates") {
    float ref[3];
    fas::sampleTexture(ref, img, 0.375f, 0.625f);
    fas::sampleTexture(rgb, img, 3.375f, -1.375f);
    for (int c = 0; c < 3; ++c) REQUIRE(rgb[c] == Approx(ref[c]).margin(1e-6));
  }

  SECTION("the bilinear footprint wraps across the image edge") {
    // u = 0: halfway between the last and the first column.
    fas::sampleTexture(rgb, img, 0.f, 0.125f);
    for (int c = 0; c < 3; ++c)
      REQUIRE(rgb[c] == Approx(0.5f * (texel(img, 3, 0, c) + texel(img, 0, 0, c))).margin(1e-6));
  }

  SECTION("non-finite coordinates do not crash") {
    fas::sampleTexture(rgb, img, NAN, INFINITY);
    for (int c = 0; c < 3; ++c) REQUIRE(std::isfinite(rgb[c]));
  }

  SECTION("invalid images are recognized") {
    fas::Image bad = img;
    bad.rgba.pop_back();
    REQUIRE(fas::textureIsValid(img));
    REQUIRE_FALSE(fas::textureIsValid(bad));
    REQUIRE_FALSE(fas::textureIsValid(fas::Image()));
  }
}

TEST_CASE("surfelize textured mesh") {
  // One triangle per texel (x, y) whose three corners all carry that texel's center UV (offset
  // by whole periods), so every sub-triangle centroid samples exactly that texel.
  const fas::Image img = makeImage();
  fas::InputModel m;
  m.images.push_back(img);
  m.materials.resize(1);
  m.materials[0].base_color_image = 0;
  m.materials[0].base_color_factor[1] = 0.5f;
  uint32_t v = 0;
  for (uint32_t y = 0; y < 4; ++y)
    for (uint32_t x = 0; x < 4; ++x) {
      const float ox = float(x), oy = float(y);
      m.positions.insert(m.positions.end(), {ox, oy, 0, ox + 1, oy, 0, ox, oy + 1, 0});
      // Wrapped copies (+1, -2) of the texel center: REPEAT must give the same texel.
      const float u = (x + 0.5f) / 4.f + 1.f, t = (y + 0.5f) / 4.f - 2.f;
      for (int k = 0; k < 3; ++k) m.uvs.insert(m.uvs.end(), {u, t});
      m.triangles.insert(m.triangles.end(), {v, v + 1, v + 2});
      v += 3;
    }
  fas::SurfelCloud cloud;
  fas::SurfelizeReport report;
  fas::surfelize(cloud, report, m, fas::SurfelizeOptions());

  SECTION("surfel colors are the texels at their UVs times the factor") {
    REQUIRE(cloud.size() == 64);
    REQUIRE(report.color_source == "texture");
    REQUIRE(cloud.has_color);
    for (uint32_t t = 0; t < 16; ++t)
      for (uint32_t s = 0; s < 4; ++s) {
        const size_t i = 4 * t + s;
        REQUIRE(cloud.colors[3 * i + 0] == Approx(texel(img, t % 4, t / 4, 0)).margin(1e-6));
        REQUIRE(cloud.colors[3 * i + 1] == Approx(0.5f * texel(img, t % 4, t / 4, 1)).margin(1e-6));
        REQUIRE(cloud.colors[3 * i + 2] == Approx(texel(img, t % 4, t / 4, 2)).margin(1e-6));
      }
  }

  SECTION("sub-triangle centroids sample their own texels") {
    // One triangle with corner UVs a, a + (1.5, 0), a + (0, 1.5): centroid k samples
    // a + 1.5 * (w_b, w_c), which with a = -0.125 lands on texel centers (see below).
    fas::InputModel big;
    big.images.push_back(img);
    big.materials.resize(1);
    big.materials[0].base_color_image = 0;
    big.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    big.triangles = {0, 1, 2};
    const float a = 0.125f - 0.25f;  // so that w = 1/6 lands at 0.125 (texel 0 center)
    big.uvs = {a, a, a + 1.5f, a, a, a + 1.5f};
    fas::surfelize(cloud, report, big, fas::SurfelizeOptions());
    REQUIRE(cloud.size() == 4);
    // Centroid uv = a + 1.5 * (w_b, w_c): w = 1/6 -> 0.125 (texel 0); w = 4/6 -> 0.875 (texel 3);
    // w = 1/3 -> 0.375 (texel 1).
    const uint32_t expected[4][2] = {{0, 0}, {3, 0}, {0, 3}, {1, 1}};
    for (size_t i = 0; i < 4; ++i)
      for (int c = 0; c < 3; ++c)
        REQUIRE(cloud.colors[3 * i + size_t(c)] ==
                Approx(texel(img, expected[i][0], expected[i][1], c)).margin(1e-6));
  }

  SECTION("vertex colors and texture multiply") {
    m.colors.assign(3 * m.vertexCount(), 0.5f);
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(report.color_source == "vertex+texture");
    REQUIRE(cloud.colors[0] == Approx(0.5f * texel(img, 0, 0, 0)).margin(1e-6));
  }

  SECTION("a texture without UVs is ignored with a note") {
    m.uvs.clear();
    fas::surfelize(cloud, report, m, fas::SurfelizeOptions());
    REQUIRE(report.color_source == "material");  // the green factor alone
    REQUIRE_FALSE(report.notes.empty());
  }
}

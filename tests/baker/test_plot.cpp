// Tests of the built-in plotting (font, axes, series colors).

#include <catch2/catch.hpp>

#include "fas/baker/plot.h"

namespace {

size_t countColor(const fas::Image& img, uint8_t r, uint8_t g, uint8_t b) {
  size_t n = 0;
  for (size_t p = 0; p < size_t(img.width) * img.height; ++p)
    n += img.rgba[4 * p] == r && img.rgba[4 * p + 1] == g && img.rgba[4 * p + 2] == b;
  return n;
}

}  // namespace

TEST_CASE("drawText", "[plot]") {
  SECTION("glyphs are 5x7 with one column of spacing") {
    fas::Image img;
    img.width = 40;
    img.height = 10;
    img.rgba.assign(40 * 10 * 4, 255);
    const uint8_t black[3] = {0, 0, 0};
    fas::drawText(img, 0, 0, "1", black);
    // '1' has 10 ink pixels: 1 + 2 + 1 + 1 + 1 + 1 + 3.
    CHECK(countColor(img, 0, 0, 0) == 10);
    CHECK(fas::textWidth("AB") == 11);
    fas::drawText(img, 10, 0, "l", black);  // lower case draws as upper case L: 6 + 5
    CHECK(countColor(img, 0, 0, 0) == 10 + 11);
  }
}

TEST_CASE("drawPlot", "[plot]") {
  std::vector<fas::PlotSeries> series(2);
  series[0] = {"geo rms", {1000, 10000, 100000}, {1e-2, 3e-3, 1e-3}};
  series[1] = {"color", {1000, 10000, 100000}, {0.1, 0.05, 0.0}};  // 0 is skipped on a log axis

  SECTION("every series is drawn in its own color, deterministically") {
    fas::Image a, b;
    fas::PlotOptions options;
    options.title = "error";
    fas::drawPlot(a, series, options);
    fas::drawPlot(b, series, options);
    CHECK(a.width == options.width);
    CHECK(a.rgba == b.rgba);
    CHECK(countColor(a, 31, 119, 180) > 200);
    CHECK(countColor(a, 214, 39, 40) > 100);
  }

  SECTION("an empty plot still has axes") {
    fas::Image a;
    fas::drawPlot(a, {}, {});
    CHECK(countColor(a, 0, 0, 0) > 1000);
  }
}

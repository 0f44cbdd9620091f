#pragma once
// Line plots drawn into an RGBA8 image (fas::Image), for the HTML report of fas-eval and
// docs/quality.md: axes, optional log scales, tick labels and a legend in a built-in 5x7 pixel
// font. No IO, no dependencies; deterministic pixels.

#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/model.h"

namespace fas {

struct PlotSeries {
  std::string label;
  std::vector<double> x;  // same length as y; points with a non-finite or (log axis) <= 0 value are skipped
  std::vector<double> y;
};

struct PlotOptions {
  uint32_t width = 760;   // [pixels]
  uint32_t height = 440;  // [pixels]
  bool log_x = true;
  bool log_y = true;
  std::string title;
  std::string x_label;
  std::string y_label;
};

// Draws the series (one color each, in order) on a white background into `out`.
void drawPlot(Image& out, const std::vector<PlotSeries>& series, const PlotOptions& options);

// Draws `text` with its top-left corner at (x, y), glyphs 5x7 pixels times `scale`, 1 pixel
// (times scale) apart. Letters are drawn upper-case (but for a lower-case x, for "x100"); characters
// without a glyph draw as '?'.
void drawText(Image& image, int x, int y, const std::string& text, const uint8_t rgb[3], int scale = 1);

// Width in pixels of drawText's output.
int textWidth(const std::string& text, int scale = 1);

}  // namespace fas

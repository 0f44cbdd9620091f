// Line plots into an RGBA8 image: a 5x7 bitmap font, Bresenham lines, decade/1-2-5 ticks.
// Nothing here is specific to surfels; it exists so reports need no plotting dependency.

#include "fas/baker/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace fas {
namespace {

struct Glyph {
  char c;
  const char* rows[7];
};

// 5x7 glyphs, '#' = ink.
const Glyph kGlyphs[] = {
    {' ', {"     ", "     ", "     ", "     ", "     ", "     ", "     "}},
    {'0', {" ### ", "#   #", "#  ##", "# # #", "##  #", "#   #", " ### "}},
    {'1', {"  #  ", " ##  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'2', {" ### ", "#   #", "    #", "   # ", "  #  ", " #   ", "#####"}},
    {'3', {"#####", "   # ", "  #  ", "   # ", "    #", "#   #", " ### "}},
    {'4', {"   # ", "  ## ", " # # ", "#  # ", "#####", "   # ", "   # "}},
    {'5', {"#####", "#    ", "#### ", "    #", "    #", "#   #", " ### "}},
    {'6', {"  ## ", " #   ", "#    ", "#### ", "#   #", "#   #", " ### "}},
    {'7', {"#####", "    #", "   # ", "  #  ", " #   ", " #   ", " #   "}},
    {'8', {" ### ", "#   #", "#   #", " ### ", "#   #", "#   #", " ### "}},
    {'9', {" ### ", "#   #", "#   #", " ####", "    #", "   # ", " ##  "}},
    {'A', {" ### ", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
    {'B', {"#### ", "#   #", "#   #", "#### ", "#   #", "#   #", "#### "}},
    {'C', {" ### ", "#   #", "#    ", "#    ", "#    ", "#   #", " ### "}},
    {'D', {"#### ", "#   #", "#   #", "#   #", "#   #", "#   #", "#### "}},
    {'E', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#####"}},
    {'F', {"#####", "#    ", "#    ", "#### ", "#    ", "#    ", "#    "}},
    {'G', {" ### ", "#   #", "#    ", "# ###", "#   #", "#   #", " ####"}},
    {'H', {"#   #", "#   #", "#   #", "#####", "#   #", "#   #", "#   #"}},
    {'I', {" ### ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", " ### "}},
    {'J', {"  ###", "   # ", "   # ", "   # ", "   # ", "#  # ", " ##  "}},
    {'K', {"#   #", "#  # ", "# #  ", "##   ", "# #  ", "#  # ", "#   #"}},
    {'L', {"#    ", "#    ", "#    ", "#    ", "#    ", "#    ", "#####"}},
    {'M', {"#   #", "## ##", "# # #", "# # #", "#   #", "#   #", "#   #"}},
    {'N', {"#   #", "#   #", "##  #", "# # #", "#  ##", "#   #", "#   #"}},
    {'O', {" ### ", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
    {'P', {"#### ", "#   #", "#   #", "#### ", "#    ", "#    ", "#    "}},
    {'Q', {" ### ", "#   #", "#   #", "#   #", "# # #", "#  # ", " ## #"}},
    {'R', {"#### ", "#   #", "#   #", "#### ", "# #  ", "#  # ", "#   #"}},
    {'S', {" ####", "#    ", "#    ", " ### ", "    #", "    #", "#### "}},
    {'T', {"#####", "  #  ", "  #  ", "  #  ", "  #  ", "  #  ", "  #  "}},
    {'U', {"#   #", "#   #", "#   #", "#   #", "#   #", "#   #", " ### "}},
    {'V', {"#   #", "#   #", "#   #", "#   #", "#   #", " # # ", "  #  "}},
    {'W', {"#   #", "#   #", "#   #", "# # #", "# # #", "# # #", " # # "}},
    {'X', {"#   #", "#   #", " # # ", "  #  ", " # # ", "#   #", "#   #"}},
    {'Y', {"#   #", "#   #", " # # ", "  #  ", "  #  ", "  #  ", "  #  "}},
    {'Z', {"#####", "    #", "   # ", "  #  ", " #   ", "#    ", "#####"}},
    {'.', {"     ", "     ", "     ", "     ", "     ", " ##  ", " ##  "}},
    {',', {"     ", "     ", "     ", "     ", " ##  ", "  #  ", " #   "}},
    {'-', {"     ", "     ", "     ", "#####", "     ", "     ", "     "}},
    {'+', {"     ", "  #  ", "  #  ", "#####", "  #  ", "  #  ", "     "}},
    {'=', {"     ", "     ", "#####", "     ", "#####", "     ", "     "}},
    {'%', {"##   ", "##  #", "   # ", "  #  ", " #   ", "#  ##", "   ##"}},
    {':', {"     ", " ##  ", " ##  ", "     ", " ##  ", " ##  ", "     "}},
    {';', {"     ", " ##  ", " ##  ", "     ", " ##  ", "  #  ", " #   "}},
    {'x', {"     ", "     ", "#   #", " # # ", "  #  ", " # # ", "#   #"}},
    {'*', {"     ", "  #  ", "# # #", " ### ", "# # #", "  #  ", "     "}},
    {'(', {"   # ", "  #  ", " #   ", " #   ", " #   ", "  #  ", "   # "}},
    {')', {" #   ", "  #  ", "   # ", "   # ", "   # ", "  #  ", " #   "}},
    {'/', {"     ", "    #", "   # ", "  #  ", " #   ", "#    ", "     "}},
    {'_', {"     ", "     ", "     ", "     ", "     ", "     ", "#####"}},
    {'?', {" ### ", "#   #", "    #", "   # ", "  #  ", "     ", "  #  "}},
};

const Glyph& glyphOf(char c) {
  if (c != 'x' && c >= 'a' && c <= 'z') c = char(c - 'a' + 'A');
  for (const Glyph& g : kGlyphs)
    if (g.c == c) return g;
  for (const Glyph& g : kGlyphs)
    if (g.c == '?') return g;
  return kGlyphs[0];
}

const uint8_t kPalette[][3] = {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}, {255, 127, 14},
                               {148, 103, 189}, {140, 86, 75}, {227, 119, 194}, {23, 190, 207}};
const uint8_t kBlack[3] = {0, 0, 0};
const uint8_t kGrid[3] = {225, 225, 225};

void setPixel(Image& img, int x, int y, const uint8_t rgb[3]) {
  if (x < 0 || y < 0 || x >= int(img.width) || y >= int(img.height)) return;
  uint8_t* p = &img.rgba[4 * (size_t(y) * img.width + size_t(x))];
  p[0] = rgb[0];
  p[1] = rgb[1];
  p[2] = rgb[2];
  p[3] = 255;
}

void drawLine(Image& img, int x0, int y0, int x1, int y1, const uint8_t rgb[3], int thickness) {
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    for (int oy = 0; oy < thickness; ++oy)
      for (int ox = 0; ox < thickness; ++ox) setPixel(img, x0 + ox - thickness / 2, y0 + oy - thickness / 2, rgb);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

std::string formatTick(double v) {
  char buf[32];
  const double a = std::fabs(v);
  if (v == 0.0)
    std::snprintf(buf, sizeof buf, "0");
  else if (a >= 1e6 || a < 1e-3)
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else if (a >= 1.0 && std::fabs(v - std::round(v)) < 1e-9 * a)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.3g", v);
  std::string s = buf;
  // "1e-04" -> "1e-4": shorter labels.
  const size_t e = s.find('e');
  if (e != std::string::npos) {
    size_t d = e + 1;
    if (d < s.size() && (s[d] == '-' || s[d] == '+')) ++d;
    while (d + 1 < s.size() && s[d] == '0') s.erase(d, 1);
    if (s[e + 1] == '+') s.erase(e + 1, 1);
  }
  return s;
}

// Tick values between lo and hi: decades (with 2 and 5 when fewer than 3 decades) on a log
// axis, 1-2-5 steps on a linear one.
std::vector<double> ticks(double lo, double hi, bool log) {
  std::vector<double> out;
  if (log) {
    const int d0 = int(std::floor(std::log10(lo))), d1 = int(std::ceil(std::log10(hi)));
    const bool fine = d1 - d0 <= 3;
    for (int d = d0; d <= d1; ++d)
      for (double m : {1.0, 2.0, 5.0}) {
        if (!fine && m != 1.0) continue;
        const double v = m * std::pow(10.0, d);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push_back(v);
      }
    return out;
  }
  const double span = hi - lo;
  const double raw = span / 6.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) out.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
  return out;
}

}  // namespace

int textWidth(const std::string& text, int scale) { return int(text.size()) * 6 * scale - (text.empty() ? 0 : scale); }

void drawText(Image& image, int x, int y, const std::string& text, const uint8_t rgb[3], int scale) {
  for (size_t i = 0; i < text.size(); ++i) {
    const Glyph& g = glyphOf(text[i]);
    const int gx = x + int(i) * 6 * scale;
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 5; ++c)
        if (g.rows[r][c] == '#')
          for (int sy = 0; sy < scale; ++sy)
            for (int sx = 0; sx < scale; ++sx) setPixel(image, gx + c * scale + sx, y + r * scale + sy, rgb);
  }
}

void drawPlot(Image& out, const std::vector<PlotSeries>& series, const PlotOptions& options) {
  out.width = options.width;
  out.height = options.height;
  out.rgba.assign(size_t(out.width) * out.height * 4, 255);

  // Data range over the drawable points.
  auto usable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!options.log_x || x > 0.0) && (!options.log_y || y > 0.0);
  };
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300;
  for (const PlotSeries& s : series)
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (usable(s.x[i], s.y[i])) {
        xlo = std::min(xlo, s.x[i]);
        xhi = std::max(xhi, s.x[i]);
        ylo = std::min(ylo, s.y[i]);
        yhi = std::max(yhi, s.y[i]);
      }
  if (xlo > xhi) {
    xlo = 1.0, xhi = 10.0, ylo = 1.0, yhi = 10.0;
  }
  auto widen = [](double& lo, double& hi, bool log) {
    if (log) {
      if (hi <= lo * 1.0001) {
        lo /= 2.0;
        hi *= 2.0;
      }
      const double f = std::pow(hi / lo, 0.04);
      lo /= f;
      hi *= f;
    } else {
      if (hi - lo <= 1e-12 * std::max(1.0, std::fabs(hi))) {
        lo -= 0.5;
        hi += 0.5;
      }
      const double m = 0.04 * (hi - lo);
      lo -= m;
      hi += m;
    }
  };
  widen(xlo, xhi, options.log_x);
  widen(ylo, yhi, options.log_y);

  // Legend width from the longest label.
  int legend_w = 0;
  for (const PlotSeries& s : series) legend_w = std::max(legend_w, textWidth(s.label) + 30);
  const int left = 64, right = int(options.width) - 16 - legend_w, top = options.title.empty() ? 22 : 46;
  const int bottom = int(options.height) - 40;
  auto px = [&](double x) {
    const double t = options.log_x ? std::log(x / xlo) / std::log(xhi / xlo) : (x - xlo) / (xhi - xlo);
    return left + int(std::lround(t * (right - left)));
  };
  auto py = [&](double y) {
    const double t = options.log_y ? std::log(y / ylo) / std::log(yhi / ylo) : (y - ylo) / (yhi - ylo);
    return bottom - int(std::lround(t * (bottom - top)));
  };

  for (double t : ticks(xlo, xhi, options.log_x)) {
    const int x = px(t);
    drawLine(out, x, top, x, bottom, kGrid, 1);
    drawLine(out, x, bottom, x, bottom + 4, kBlack, 1);
    const std::string label = formatTick(t);
    drawText(out, x - textWidth(label) / 2, bottom + 8, label, kBlack);
  }
  for (double t : ticks(ylo, yhi, options.log_y)) {
    const int y = py(t);
    drawLine(out, left, y, right, y, kGrid, 1);
    drawLine(out, left - 4, y, left, y, kBlack, 1);
    const std::string label = formatTick(t);
    drawText(out, left - 8 - textWidth(label), y - 3, label, kBlack);
  }
  drawLine(out, left, top, left, bottom, kBlack, 1);
  drawLine(out, left, bottom, right, bottom, kBlack, 1);
  drawLine(out, right, top, right, bottom, kBlack, 1);
  drawLine(out, left, top, right, top, kBlack, 1);

  for (size_t si = 0; si < series.size(); ++si) {
    const PlotSeries& s = series[si];
    const uint8_t* rgb = kPalette[si % (sizeof kPalette / sizeof kPalette[0])];
    // Points sorted by x so the polyline reads left to right.
    std::vector<std::pair<double, double>> pts;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (usable(s.x[i], s.y[i])) pts.push_back({s.x[i], s.y[i]});
    std::stable_sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < pts.size(); ++i) {
      const int x = px(pts[i].first), y = py(pts[i].second);
      if (i > 0) drawLine(out, px(pts[i - 1].first), py(pts[i - 1].second), x, y, rgb, 2);
      for (int oy = -2; oy <= 2; ++oy)
        for (int ox = -2; ox <= 2; ++ox) setPixel(out, x + ox, y + oy, rgb);
    }
    const int ly = top + 6 + int(si) * 14;
    drawLine(out, right + 10, ly + 3, right + 26, ly + 3, rgb, 2);
    drawText(out, right + 30, ly, s.label, kBlack);
  }

  if (!options.title.empty()) drawText(out, left, 8, options.title, kBlack, 2);
  if (!options.x_label.empty())
    drawText(out, (left + right) / 2 - textWidth(options.x_label) / 2, int(options.height) - 16, options.x_label, kBlack);
  if (!options.y_label.empty()) drawText(out, 4, top - 14, options.y_label, kBlack);
}

}  // namespace fas

#pragma once
// Deterministic CPU surfel splat renderer for previews and image-space error (docs/metrics.md).
//
// Each surfel is an oriented disk. A pixel is covered by a disk when the ray through the pixel's
// center hits the disk (an exact perspective ellipse, no screen-space approximation). Two passes:
//   1. visibility: nearest hit depth per pixel (back-facing disks culled);
//   2. blending: every disk hit within depth_tolerance of that depth adds its color and normal
//      with weight 1 - 0.9 (rho / r)^2, so overlapping disks of one surface blend smoothly and
//      disks behind it are hidden.
// Shading (Lambert + ambient, a headlight at the eye): color = albedo * (ambient + (1 - ambient)
// * max(0, n . l)), l the unit vector from the surface point to the eye, n the blended normal.
// Sequential and in disk order, so output is byte-identical run to run.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fas/data/surfels.h"

namespace fas {

struct RenderView {
  std::string name;           // "px", "nx", ... (see canonicalViews)
  float eye[3] = {0.f, 0.f, 1.f};
  float target[3] = {0.f, 0.f, 0.f};
  float up[3] = {0.f, 1.f, 0.f};
  float fov_y_deg = 40.f;     // vertical field of view [degrees]
  float scene_radius = 1.f;   // radius of the framed bounding sphere [model units]; scales depth_tolerance
};

struct RenderOptions {
  uint32_t width = 256;   // [pixels]
  uint32_t height = 256;  // [pixels]
  // Disks whose hit lies within this distance behind the nearest hit are blended.
  // [Limit: >= 0] [Units: fraction of RenderView::scene_radius]
  float depth_tolerance = 0.02f;
  float ambient = 0.25f;                      // [0, 1]
  float background[3] = {1.f, 1.f, 1.f};      // linear RGB of uncovered pixels
  bool cull_backfaces = true;                 // skip disks whose normal faces away from the eye
};

// Linear-RGB color, depth and normal of one rendered view; rows top to bottom.
struct Framebuffer {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<float> color;   // 3 per pixel, linear RGB, shaded
  std::vector<float> depth;   // 1 per pixel: distance along the view axis [model units]; +inf where uncovered
  std::vector<float> normal;  // 3 per pixel: world-space unit normal; 0 where uncovered
  size_t coveredPixels() const;
};

// Center and radius of a sphere enclosing every disk (center of the bounding box of the disks).
void boundingSphere(float out_center[3], float& out_radius, const SurfelCloud& cloud);

// The canonical views around a bounding sphere: 6 axis views ("px" looks from +x at the
// center, then "nx", "py", "ny", "pz", "nz") and 2 diagonals ("d1" from (+1,+1,+1), "d2" from
// (-1,+1,-1)), each at the distance where the sphere fills the vertical field of view.
// Views are y-up except the ±y views, which are -z / +z up. Returns the count (8).
size_t canonicalViews(std::vector<RenderView>& out, const float center[3], float radius, float fov_y_deg = 40.f);

// Renders `cloud` from `view` into `out` (resized to options.width x options.height).
void renderSurfels(Framebuffer& out, const SurfelCloud& cloud, const RenderView& view, const RenderOptions& options = {});

// Image-space error between two framebuffers of equal size, on the sRGB-encoded shaded colors in
// [0, 1] (what a PNG of the view would hold). PSNR over the 3 channels with peak 1 [dB]; +inf
// when equal.
double imagePsnr(const Framebuffer& a, const Framebuffer& b);
// Mean SSIM (Wang et al. 2004) on the luma Y' = 0.299 R' + 0.587 G' + 0.114 B' of the
// sRGB-encoded colors: 11x11 Gaussian window (sigma 1.5), K1 = 0.01, K2 = 0.03, L = 1, over the
// pixels whose window fits in the image. 1 when equal.
double imageSsim(const Framebuffer& a, const Framebuffer& b);

// RGBA8 sRGB-encoded pixels of the shaded color (alpha 255), rows top to bottom: for PNG output.
void framebufferToSrgb8(std::vector<uint8_t>& out_rgba, const Framebuffer& fb);

}  // namespace fas

// CPU surfel splatting for previews and image-space error. Not the paper's renderer (the
// paper shows EWA-splatted images, Sec. 6); a simpler exact ray-disk splatter with a
// two-pass depth-tolerance blend in the spirit of Zwicker et al.'s surface splatting
// visibility pass:
//
//   for each disk: project its bounding box -> pixel rectangle; for each pixel: ray-disk hit ->
//     pass 1: zmin[pixel] = min(zmin, t)
//   for each disk, pixel: hit with t <= zmin + eps -> accumulate w * albedo, w * normal, w
//   shade: albedo / W * (ambient + (1 - ambient) * max(0, n . l))
//
// Everything runs in disk order on one thread, so the float sums are reproducible.

#include "fas/baker/render.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "fas/data/color.h"

namespace fas {
namespace {

constexpr double kPi = 3.14159265358979323846;

inline void normalize3(float* v) {
  const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (len > 0.f) {
    v[0] /= len;
    v[1] /= len;
    v[2] /= len;
  }
}

inline void cross3(float* out, const float* a, const float* b) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

inline float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

struct CameraFrame {
  float eye[3], f[3], r[3], u[3];
  float tan_x, tan_y;  // half-extents of the image plane at distance 1
  float near_z;
  std::vector<float> sx, sy;  // image-plane coordinate of every pixel column / row center
};

CameraFrame makeFrame(const RenderView& view, uint32_t width, uint32_t height) {
  CameraFrame c;
  for (int k = 0; k < 3; ++k) {
    c.eye[k] = view.eye[k];
    c.f[k] = view.target[k] - view.eye[k];
  }
  normalize3(c.f);
  cross3(c.r, c.f, view.up);
  normalize3(c.r);
  cross3(c.u, c.r, c.f);
  c.tan_y = float(std::tan(double(view.fov_y_deg) * kPi / 360.0));
  c.tan_x = c.tan_y * float(width) / float(height);
  c.near_z = 1e-4f * std::max(view.scene_radius, 1e-20f);
  c.sx.resize(width);
  c.sy.resize(height);
  for (uint32_t x = 0; x < width; ++x) c.sx[x] = (2.f * (float(x) + 0.5f) / float(width) - 1.f) * c.tan_x;
  for (uint32_t y = 0; y < height; ++y) c.sy[y] = (1.f - 2.f * (float(y) + 0.5f) / float(height)) * c.tan_y;
  return c;
}

// Pixel rectangle [x0, x1) x [y0, y1) that may contain the disk; false when nothing is visible.
bool diskPixelRect(int& x0, int& x1, int& y0, int& y1, const CameraFrame& cam, const float* c, const float* n,
                   float radius, uint32_t width, uint32_t height) {
  float ext[3];
  for (int k = 0; k < 3; ++k) ext[k] = radius * std::sqrt(std::max(0.f, 1.f - n[k] * n[k])) * 1.0001f + 1e-7f * radius;
  float px_lo = std::numeric_limits<float>::max(), px_hi = -px_lo, py_lo = px_lo, py_hi = -px_lo;
  int behind = 0;
  for (int corner = 0; corner < 8; ++corner) {
    float q[3];
    for (int k = 0; k < 3; ++k) q[k] = c[k] + ((corner >> k) & 1 ? ext[k] : -ext[k]) - cam.eye[k];
    const float z = dot3(q, cam.f);
    if (z <= cam.near_z) {
      ++behind;
      continue;
    }
    const float sx = dot3(q, cam.r) / z, sy = dot3(q, cam.u) / z;
    px_lo = std::min(px_lo, sx);
    px_hi = std::max(px_hi, sx);
    py_lo = std::min(py_lo, sy);
    py_hi = std::max(py_hi, sy);
  }
  if (behind == 8) return false;
  if (behind > 0) {
    // The box straddles the eye plane: any pixel may see it.
    x0 = 0, y0 = 0, x1 = int(width), y1 = int(height);
    return true;
  }
  // Image-plane -> pixel coordinates (pixel centers at integer + 0.5).
  const float fx0 = (px_lo / cam.tan_x + 1.f) * 0.5f * float(width) - 0.5f;
  const float fx1 = (px_hi / cam.tan_x + 1.f) * 0.5f * float(width) - 0.5f;
  const float fy0 = (1.f - py_hi / cam.tan_y) * 0.5f * float(height) - 0.5f;
  const float fy1 = (1.f - py_lo / cam.tan_y) * 0.5f * float(height) - 0.5f;
  if (fx1 < -1.f || fy1 < -1.f || fx0 > float(width) || fy0 > float(height)) return false;
  x0 = std::max(0, int(std::floor(fx0)));
  y0 = std::max(0, int(std::floor(fy0)));
  x1 = std::min(int(width), int(std::ceil(fx1)) + 1);
  y1 = std::min(int(height), int(std::ceil(fy1)) + 1);
  return x0 < x1 && y0 < y1;
}

// Calls fn(pixel, t, q2 = (rho / r)^2) for every pixel whose center ray hits the disk.
template <typename Fn>
void forEachHit(const CameraFrame& cam, const float* c, const float* n, float radius, uint32_t width,
                uint32_t height, Fn&& fn) {
  int x0, x1, y0, y1;
  if (!diskPixelRect(x0, x1, y0, y1, cam, c, n, radius, width, height)) return;
  const float w[3] = {c[0] - cam.eye[0], c[1] - cam.eye[1], c[2] - cam.eye[2]};
  const float wn = dot3(w, n);
  const float fn_ = dot3(cam.f, n), rn = dot3(cam.r, n), un = dot3(cam.u, n);
  const float r2 = radius * radius;
  const float inv_r2 = 1.f / r2;
  for (int y = y0; y < y1; ++y) {
    const float sy = cam.sy[size_t(y)];
    for (int x = x0; x < x1; ++x) {
      const float sx = cam.sx[size_t(x)];
      // Ray D = f + sx r + sy u (unnormalized, so t is the depth along f).
      const float denom = fn_ + sx * rn + sy * un;
      if (std::fabs(denom) < 1e-7f) continue;
      const float t = wn / denom;
      if (t <= cam.near_z) continue;
      float off2 = 0.f;
      for (int k = 0; k < 3; ++k) {
        const float d = t * (cam.f[k] + sx * cam.r[k] + sy * cam.u[k]) - w[k];
        off2 += d * d;
      }
      if (off2 > r2) continue;
      fn(size_t(y) * width + size_t(x), t, off2 * inv_r2);
    }
  }
}

double srgbOf(float linear) { return double(linearToSrgb(linear)); }

}  // namespace

size_t Framebuffer::coveredPixels() const {
  size_t n = 0;
  for (float d : depth) n += std::isfinite(d) ? 1 : 0;
  return n;
}

void boundingSphere(float out_center[3], float& out_radius, const SurfelCloud& cloud) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < cloud.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(cloud.positions[3 * i + k]) - cloud.radii[i]);
      hi[k] = std::max(hi[k], double(cloud.positions[3 * i + k]) + cloud.radii[i]);
    }
  if (cloud.size() == 0) {
    out_center[0] = out_center[1] = out_center[2] = 0.f;
    out_radius = 1.f;
    return;
  }
  double r = 0.0;
  for (int k = 0; k < 3; ++k) out_center[k] = float(0.5 * (lo[k] + hi[k]));
  for (size_t i = 0; i < cloud.size(); ++i) {
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = double(cloud.positions[3 * i + k]) - out_center[k];
      d2 += d * d;
    }
    r = std::max(r, std::sqrt(d2) + cloud.radii[i]);
  }
  out_radius = float(r > 0.0 ? r : 1.0);
}

size_t canonicalViews(std::vector<RenderView>& out, const float center[3], float radius, float fov_y_deg) {
  struct Dir {
    const char* name;
    float d[3];
    float up[3];
  };
  const float s = 1.f / std::sqrt(3.f);
  const Dir dirs[8] = {
      {"px", {1, 0, 0}, {0, 1, 0}},  {"nx", {-1, 0, 0}, {0, 1, 0}}, {"py", {0, 1, 0}, {0, 0, -1}},
      {"ny", {0, -1, 0}, {0, 0, 1}}, {"pz", {0, 0, 1}, {0, 1, 0}},  {"nz", {0, 0, -1}, {0, 1, 0}},
      {"d1", {s, s, s}, {0, 1, 0}},  {"d2", {-s, s, -s}, {0, 1, 0}},
  };
  // The sphere fills the vertical field of view: distance = R / sin(fov / 2).
  const float dist = radius / float(std::sin(double(fov_y_deg) * kPi / 360.0));
  out.clear();
  for (const Dir& d : dirs) {
    RenderView v;
    v.name = d.name;
    for (int k = 0; k < 3; ++k) {
      v.target[k] = center[k];
      v.eye[k] = center[k] + dist * d.d[k];
      v.up[k] = d.up[k];
    }
    v.fov_y_deg = fov_y_deg;
    v.scene_radius = radius;
    out.push_back(v);
  }
  return out.size();
}

void renderSurfels(Framebuffer& out, const SurfelCloud& cloud, const RenderView& view, const RenderOptions& options) {
  assert(options.width > 0 && options.height > 0);
  const uint32_t W = options.width, H = options.height;
  const size_t pixels = size_t(W) * H;
  const CameraFrame cam = makeFrame(view, W, H);
  out.width = W;
  out.height = H;
  out.depth.assign(pixels, std::numeric_limits<float>::infinity());
  out.color.assign(3 * pixels, 0.f);
  out.normal.assign(3 * pixels, 0.f);
  std::vector<float> weight(pixels, 0.f);

  auto faces = [&](size_t i) {
    if (!options.cull_backfaces) return true;
    const float* c = &cloud.positions[3 * i];
    const float* n = &cloud.normals[3 * i];
    const float to_eye[3] = {cam.eye[0] - c[0], cam.eye[1] - c[1], cam.eye[2] - c[2]};
    return dot3(n, to_eye) > 0.f;
  };

  // Pass 1: visibility.
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!faces(i) || !(cloud.radii[i] > 0.f)) continue;
    forEachHit(cam, &cloud.positions[3 * i], &cloud.normals[3 * i], cloud.radii[i], W, H,
               [&](size_t p, float t, float) { out.depth[p] = std::min(out.depth[p], t); });
  }
  // Pass 2: blend the disks within the tolerance of the visible surface.
  const float eps = options.depth_tolerance * view.scene_radius;
  for (size_t i = 0; i < cloud.size(); ++i) {
    if (!faces(i) || !(cloud.radii[i] > 0.f)) continue;
    const float* n = &cloud.normals[3 * i];
    const float* a = &cloud.colors[3 * i];
    forEachHit(cam, &cloud.positions[3 * i], n, cloud.radii[i], W, H, [&](size_t p, float t, float q2) {
      if (t > out.depth[p] + eps) return;
      const float w = 1.f - 0.9f * q2;
      weight[p] += w;
      for (int k = 0; k < 3; ++k) {
        out.color[3 * p + k] += w * a[k];
        out.normal[3 * p + k] += w * n[k];
      }
    });
  }
  // Shade.
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      float* c = &out.color[3 * p];
      float* n = &out.normal[3 * p];
      if (!(weight[p] > 0.f)) {
        for (int k = 0; k < 3; ++k) c[k] = options.background[k];
        out.depth[p] = std::numeric_limits<float>::infinity();
        continue;
      }
      normalize3(n);
      float l[3] = {-(cam.f[0] + cam.sx[x] * cam.r[0] + cam.sy[y] * cam.u[0]),
                    -(cam.f[1] + cam.sx[x] * cam.r[1] + cam.sy[y] * cam.u[1]),
                    -(cam.f[2] + cam.sx[x] * cam.r[2] + cam.sy[y] * cam.u[2])};
      normalize3(l);
      const float shade = options.ambient + (1.f - options.ambient) * std::max(0.f, dot3(n, l));
      for (int k = 0; k < 3; ++k) c[k] = c[k] / weight[p] * shade;
    }
}

double imagePsnr(const Framebuffer& a, const Framebuffer& b) {
  assert(a.width == b.width && a.height == b.height);
  double sum = 0.0;
  const size_t n = a.color.size();
  for (size_t i = 0; i < n; ++i) {
    const double e = srgbOf(a.color[i]) - srgbOf(b.color[i]);
    sum += e * e;
  }
  const double mse = n > 0 ? sum / double(n) : 0.0;
  return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
}

double imageSsim(const Framebuffer& a, const Framebuffer& b) {
  assert(a.width == b.width && a.height == b.height);
  const int W = int(a.width), H = int(a.height);
  constexpr int kRadius = 5;
  if (W < 2 * kRadius + 1 || H < 2 * kRadius + 1) return a.color == b.color ? 1.0 : 0.0;
  double g[2 * kRadius + 1], gsum = 0.0;
  for (int i = -kRadius; i <= kRadius; ++i) gsum += g[i + kRadius] = std::exp(-double(i * i) / (2.0 * 1.5 * 1.5));
  for (double& v : g) v /= gsum;
  const size_t n = size_t(W) * H;
  std::vector<double> ya(n), yb(n);
  for (size_t p = 0; p < n; ++p) {
    ya[p] = 0.299 * srgbOf(a.color[3 * p]) + 0.587 * srgbOf(a.color[3 * p + 1]) + 0.114 * srgbOf(a.color[3 * p + 2]);
    yb[p] = 0.299 * srgbOf(b.color[3 * p]) + 0.587 * srgbOf(b.color[3 * p + 1]) + 0.114 * srgbOf(b.color[3 * p + 2]);
  }
  // Five moments, blurred horizontally then vertically over the valid region.
  std::vector<double> h(5 * n, 0.0);
  for (int y = 0; y < H; ++y)
    for (int x = kRadius; x < W - kRadius; ++x) {
      double m[5] = {0, 0, 0, 0, 0};
      for (int i = -kRadius; i <= kRadius; ++i) {
        const size_t p = size_t(y) * W + size_t(x + i);
        const double wgt = g[i + kRadius];
        m[0] += wgt * ya[p];
        m[1] += wgt * yb[p];
        m[2] += wgt * ya[p] * ya[p];
        m[3] += wgt * yb[p] * yb[p];
        m[4] += wgt * ya[p] * yb[p];
      }
      for (int k = 0; k < 5; ++k) h[5 * (size_t(y) * W + x) + k] = m[k];
    }
  const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  double total = 0.0;
  size_t count = 0;
  for (int y = kRadius; y < H - kRadius; ++y)
    for (int x = kRadius; x < W - kRadius; ++x) {
      double m[5] = {0, 0, 0, 0, 0};
      for (int i = -kRadius; i <= kRadius; ++i) {
        const size_t p = size_t(y + i) * W + size_t(x);
        for (int k = 0; k < 5; ++k) m[k] += g[i + kRadius] * h[5 * p + k];
      }
      const double va = m[2] - m[0] * m[0], vb = m[3] - m[1] * m[1], cov = m[4] - m[0] * m[1];
      total += ((2.0 * m[0] * m[1] + c1) * (2.0 * cov + c2)) /
               ((m[0] * m[0] + m[1] * m[1] + c1) * (va + vb + c2));
      ++count;
    }
  return total / double(count);
}

void framebufferToSrgb8(std::vector<uint8_t>& out_rgba, const Framebuffer& fb) {
  const size_t n = size_t(fb.width) * fb.height;
  out_rgba.resize(4 * n);
  for (size_t p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k) out_rgba[4 * p + k] = linearToSrgbByte(fb.color[3 * p + k]);
    out_rgba[4 * p + 3] = 255;
  }
}

}  // namespace fas

// splat_viewer: a small CPU splat renderer over the runtime's continuous cut with morphing,
// writing PNG frames at several distances so a person can look at the LOD.
//
// Each selected node is drawn as lerp(parent surfel, node surfel, t) (select.h: the morph
// factor), as a screen-space disk of the projected radius, depth-tested, Lambert-shaded
// linear color converted to sRGB. The model is a synthetic height field with a checker color
// pattern (built in memory: the pool attributes of every node, as a baked asset stores them).
//
// Usage: splat_viewer [--out DIR] [--check]
//   --check: exit 1 unless every frame has drawn pixels and the drawn surfel count grows as
//            the camera approaches (used as a CTest).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "fas/formats/image.h"
#include "fas/runtime/select.h"
#include "runtime/synthetic_hierarchy.h"

namespace {

constexpr int kWidth = 640, kHeight = 360;

uint8_t toSrgb8(float linear) {
  const float c = std::clamp(linear, 0.f, 1.f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.f));
}

struct Frame {
  std::vector<uint8_t> rgb = std::vector<uint8_t>(size_t(kWidth) * kHeight * 3, 0);
  std::vector<float> depth = std::vector<float>(size_t(kWidth) * kHeight, INFINITY);
  uint32_t covered = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir = ".";
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--check")) check = true;
    else {
      std::fprintf(stderr, "usage: splat_viewer [--out DIR] [--check]\n");
      return 1;
    }
  }
  const auto asset = fas::test::makeGridHierarchy(512, 512, 64, 12.f, /*with_surfels=*/true);
  const fas::rt::HierarchyView view = asset.view();
  std::vector<uint8_t> vscratch(fas::rt::validateScratchBound(view.node_count));
  if (fas::rt::validateHierarchy(view, vscratch.data(), vscratch.size()) != fas::rt::Status::Ok) {
    std::fprintf(stderr, "splat_viewer: invalid hierarchy\n");
    return 1;
  }
  std::vector<uint32_t> nodes(fas::rt::selectCutBound(view)), parents(nodes.size());
  std::vector<float> morph(nodes.size());
  std::vector<uint8_t> scratch(fas::rt::selectScratchBound(view));

  const glm::vec3 center(256.f, 256.f, 0.f);
  const glm::vec3 direction = glm::normalize(glm::vec3(0.2f, -0.7f, 0.7f));
  const glm::vec3 light = glm::normalize(glm::vec3(0.4f, -0.3f, 0.85f));
  const float fov = 0.9f;
  const float distances[] = {2500.f, 1200.f, 600.f, 250.f, 100.f};
  uint32_t previous_count = 0;
  bool ok = true;
  for (int f = 0; f < 5; ++f) {
    const glm::vec3 eye = center + direction * distances[f];
    const glm::mat4 view_m = glm::lookAt(eye, center, glm::vec3(0, 0, 1));
    const glm::mat4 proj = glm::perspective(fov, float(kWidth) / kHeight, 1.f, 20000.f);
    const glm::mat4 vp = proj * view_m;
    float planes[24];
    fas::rt::frustumPlanesFromMatrix(planes, glm::value_ptr(vp));
    fas::rt::ViewParams params;
    params.camera_position[0] = eye.x, params.camera_position[1] = eye.y, params.camera_position[2] = eye.z;
    params.fov_y = fov;
    params.viewport_height = float(kHeight);
    params.pixel_error = 0.5f;
    params.frustum_planes = planes;
    fas::rt::CutOutput out;
    out.nodes = nodes.data(), out.parents = parents.data(), out.morph = morph.data();
    out.capacity = uint32_t(nodes.size());
    if (fas::rt::selectCut(out, view, params, scratch.data(), scratch.size()) != fas::rt::Status::Ok) {
      std::fprintf(stderr, "splat_viewer: selection failed\n");
      return 1;
    }

    Frame frame;
    for (size_t i = 0; i < frame.rgb.size(); i += 3) frame.rgb[i] = 20, frame.rgb[i + 1] = 24, frame.rgb[i + 2] = 32;
    const float scale = fas::rt::projectionScale(fov, float(kHeight));
    for (uint32_t i = 0; i < out.count; ++i) {
      const uint32_t n = nodes[i];
      const uint32_t p = parents[i] == fas::rt::kNoNode ? n : parents[i];
      const float t = morph[i];
      auto lerp3 = [&](const std::vector<float>& a) {
        return glm::mix(glm::vec3(a[3 * p], a[3 * p + 1], a[3 * p + 2]), glm::vec3(a[3 * n], a[3 * n + 1], a[3 * n + 2]), t);
      };
      const glm::vec3 pos = lerp3(asset.positions), color = lerp3(asset.colors);
      const glm::vec3 normal = glm::normalize(lerp3(asset.normals));
      const float radius = asset.radii[p] + (asset.radii[n] - asset.radii[p]) * t;
      const glm::vec4 clip = vp * glm::vec4(pos, 1.f);
      if (clip.w <= 1.f) continue;
      const float sx = (clip.x / clip.w * 0.5f + 0.5f) * kWidth, sy = (0.5f - clip.y / clip.w * 0.5f) * kHeight;
      const float depth = clip.w;
      const float pr = std::max(0.5f, radius * scale / depth);
      const float shade = 0.25f + 0.75f * std::max(0.f, glm::dot(normal, light));
      const uint8_t r = toSrgb8(color.r * shade), g = toSrgb8(color.g * shade), b = toSrgb8(color.b * shade);
      const int x0 = std::max(0, int(std::floor(sx - pr))), x1 = std::min(kWidth - 1, int(std::ceil(sx + pr)));
      const int y0 = std::max(0, int(std::floor(sy - pr))), y1 = std::min(kHeight - 1, int(std::ceil(sy + pr)));
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const float dx = x + 0.5f - sx, dy = y + 0.5f - sy;
          if (dx * dx + dy * dy > pr * pr) continue;
          float& zb = frame.depth[size_t(y) * kWidth + x];
          if (depth >= zb) continue;
          if (std::isinf(zb)) ++frame.covered;
          zb = depth;
          uint8_t* px = &frame.rgb[(size_t(y) * kWidth + x) * 3];
          px[0] = r, px[1] = g, px[2] = b;
        }
    }
    const std::string path = out_dir + "/splat_frame_" + std::to_string(f) + ".png";
    std::string error;
    if (!fas::writePng(path, frame.rgb.data(), kWidth, kHeight, 3, error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    std::printf("frame %d: distance %6.0f, %7u surfels drawn, %5.1f%% of pixels covered -> %s\n", f,
                distances[f], out.count, 100.0 * frame.covered / (kWidth * kHeight), path.c_str());
    if (frame.covered < uint32_t(kWidth * kHeight / 100)) ok = false;  // at least 1% drawn
    if (f > 0 && out.count <= previous_count) ok = false;
    previous_count = out.count;
  }
  if (check && !ok) {
    std::fprintf(stderr, "splat_viewer: a frame is empty or the surfel count does not grow as the camera approaches\n");
    return 1;
  }
  return 0;
}

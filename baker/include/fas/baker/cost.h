#pragma once
// Collapse cost of a local neighborhood B_i, Section 4, Eq. 1-6, one named function per term,
// plus the "Robust" variant that fas uses by default (see docs/algorithm.md for the numbers).
//
//   h_i = a_i * e_i * [alpha * w_i * f_i + (1 - alpha) * (1 - w_i) * g_i]        (Eq. 1, Literal)
//   h_i = a_i * (e_i + kRadiusRegularityFloor)
//             * [alpha * f_i + (1 - alpha) * g_i + kVariationFloor]            (Robust)
//
// Literal is exactly as printed; its degenerate cases are decided as follows:
//   - e_i = 0 for equal radii (paper-notes 1): kept, h_i = 0.
//   - w_i = f/(f+g) with f = g = 0 (paper-notes 2): w_i = 1/2 (the bracket is 0 either way).
//   - color normalizer 0 (all input colors equal, paper-notes 3): g_i = 0.
// Robust replaces the adaptive weight by the plain convex combination (Eq. 6 makes the bracket
// (alpha f^2 + (1-alpha) g^2)/(f+g), which at alpha = 1 *decreases* with color variation, so
// alpha stops being a monotone slider), and adds floors to e_i and to the bracket so that no
// neighborhood costs 0: the cost of a featureless region is then proportional to its area a_i
// and the representative, being larger, waits for its neighbors instead of being merged again
// at once (the zero-cost runaway of paper-notes "Observed effects").
//
// Colors: the SurfelCloud holds linear RGB; the color variation g_i and its normalizer work in
// OKLab (a perceptual space: equal distances look about equally different), paper-notes 13.
// Averaging (Eq. 9, representative colors) stays in linear RGB.

#include <cstddef>
#include <cstdint>

namespace fas {

enum class CostVariant : uint8_t { Robust, Literal };

inline constexpr float kRadiusRegularityFloor = 0.25f;  // Robust: added to e_i (Eq. 2)
inline constexpr float kVariationFloor = 0.02f;         // Robust: added to the bracket of Eq. 1
inline constexpr float kMinColorRange = 0.25f;          // Robust: lower bound of the Eq. 5 normalizer [OKLab units]

// The attributes of a neighborhood's members: members[k] indexes the arrays (3 floats per
// normal/color, 1 per radius). `colors` are in the space g_i is measured in (OKLab here).
struct MemberView {
  const uint32_t* members;
  size_t count;
  const float* radii;
  const float* normals;
  const float* colors;  // may be null: geometry-only
};

// a_i = |B_i| * pi * rbar^2 (Eq. 3) [model units^2].
float sizeTerm(const MemberView& b);
// e_i = stddev(r) / mean(r) over B_i (Eq. 2); 0 for equal radii (paper-notes 1).
float radiusRegularity(const MemberView& b);
// f_i = 1/2 * area-weighted standard deviation of the normals (Eq. 4), in [0, 1].
float normalVariation(const MemberView& b);
// g_i = area-weighted standard deviation of the colors / color_normalizer (Eq. 5); 0 when the
// normalizer is 0 or the view has no colors.
float colorVariation(const MemberView& b, float color_normalizer);
// w_i = f / (f + g) (Eq. 6); 1/2 when f = g = 0 (paper-notes 2).
float adaptiveWeight(float f, float g);

struct CostTerms {
  float a = 0.f, e = 0.f, f = 0.f, g = 0.f;
};
CostTerms costTerms(const MemberView& b, float color_normalizer);

// Eq. 1 (Literal) or the Robust form above, from the terms. alpha in [0, 1]. has_color = false:
// g = 0 and, for Robust, the bracket is f + floor whatever alpha (a geometry-only model has only
// geometric fidelity to keep); for Literal, w = 1 whenever f > 0, as the formula gives.
float combineCost(const CostTerms& t, float alpha, CostVariant variant, bool has_color);

// The normalizer of Eq. 5: the largest distance between any two of `count` 3D points (the
// diameter of the color set), computed exactly (see cost.cpp for the method). `measured_pairs`
// (optional) gets how many point pairs were measured: the work beyond the O(n log n) tree.
float pointSetDiameter(const float* points, size_t count, uint64_t* measured_pairs = nullptr);

// Linear RGB -> OKLab (Ottosson 2020). 3 floats in, 3 floats out.
void linearRgbToOklab(float out_lab[3], const float rgb[3]);

}  // namespace fas

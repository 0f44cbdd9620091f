#pragma once
// The representative surfel of a collapsed neighborhood, Section 5.1:
//   - normal: the area-weighted (r_j^2) least-squares plane P through the member centers, or
//     (plane_of_disks) of the member disks: the centers' second moments plus each disk's own
//     extent, r_j^2 / 4 along every direction in its plane (the paper fits "based on their
//     positions and sizes"; on noisy scans a few centers tilt the centers' plane,
//     docs/algorithm.md "The plane of the disks"). Oriented to agree with the area-weighted
//     mean of the member normals (paper-notes 5). Degenerate fits (second-smallest eigenvalue
//     ~ 0: with the centers only, two members or collinear centers; with the disks, only
//     collinear centers of disks tiny against their distances) use the mean normal made
//     orthogonal to the line of centers, so the plane still holds the centers (or the mean
//     normal itself when it is parallel to that line);
//   - position: Eq. 7 (the |r_j^2 n_j . n_P|-weighted mean of the centers projected onto P);
//   - radius: Eq. 8 literally adds the *minor* semi-axis |r_j n_j . n_P| of a member's projected
//     disk, which can leave the major axis uncovered where members are tilted (paper-notes 4).
//     The default adds r_j (the major semi-axis), so the representative covers every member's
//     projection: r = max_j (|p'_j - p| + r_j).
//   - color: the visibility sampling of Eq. 9 (samples on the new disk, lines along n, the hit
//     closest to a viewer far outside along +n wins; b_m = 0 for misses; no hit at all -> the
//     area-weighted mean color), averaged in linear RGB, seeded.
// Plus the error bound recorded per node (hierarchy.h): the largest distance from a child's disk
// to the parent's disk, which bounds every point of the child disk (distance to a convex set is
// convex, so its maximum over a disk is reached on the rim).

#include <cstddef>
#include <cstdint>

namespace fas {

// Eq. 9 sample count: kEq9SamplesPerMemberArea samples per mean member disk area of the new
// disk's area, clamped to [kEq9MinSamples, kEq9MaxSamples].
inline constexpr float kEq9SamplesPerMemberArea = 4.f;
inline constexpr uint32_t kEq9MinSamples = 8;
inline constexpr uint32_t kEq9MaxSamples = 64;

// The arrays the member indices point into (3 floats per position/normal/color, 1 per radius).
struct SurfelArrays {
  const float* positions;
  const float* normals;
  const float* radii;
  const float* colors;  // linear RGB
};

struct RepresentativeOptions {
  bool literal_radius = false;  // true: Eq. 8 as printed (minor semi-axis), see paper-notes 4
  bool visibility_color = true; // false: area-weighted mean color instead of Eq. 9
  bool plane_of_disks = false;  // true: the plane of the member disks, not only their centers (above)
  uint64_t seed = 1;            // Eq. 9 sampling seed (combine with a per-collapse id)
};

struct RepresentativeInfo {
  bool degenerate_fit = false;   // the plane fit fell back (two members / collinear / no normal)
  uint32_t eq9_samples = 0;      // samples drawn
  uint32_t eq9_hits = 0;         // samples with b_m = 1
};

// Area-weighted least-squares plane of the member centers, or of the member disks (of_disks):
// centroid (out_point) and unit normal (out_normal), oriented along the area-weighted mean
// normal. Returns false if the fit was degenerate and the fallback normal was used.
bool fitPlane(float out_point[3], float out_normal[3], const SurfelArrays& s, const uint32_t* members, size_t count,
              bool of_disks = false);

// Eq. 7: position on the plane (point, normal).
void representativePosition(float out_p[3], const SurfelArrays& s, const uint32_t* members, size_t count,
                            const float plane_point[3], const float plane_normal[3]);

// Eq. 8 (literal) or the covering radius (default), around position p on plane normal n.
float representativeRadius(const SurfelArrays& s, const uint32_t* members, size_t count, const float p[3],
                           const float n[3], bool literal);

// Eq. 9 for a disk (p, n, r); `sample_seed` fixes the samples. Writes linear RGB.
void visibilityColor(float out_rgb[3], RepresentativeInfo* info, const SurfelArrays& s, const uint32_t* members,
                     size_t count, const float p[3], const float n[3], float r, uint64_t sample_seed);

// Area-weighted mean color (the Eq. 9 fallback), linear RGB.
void meanColor(float out_rgb[3], const SurfelArrays& s, const uint32_t* members, size_t count);

// The geometry of the representative (plane fit, Eq. 7, Eq. 8): what the simplifier's guards
// judge before a collapse, so that a deferred one costs no color samples.
void representativeGeometry(float out_p[3], float out_n[3], float* out_r, RepresentativeInfo* info,
                            const SurfelArrays& s, const uint32_t* members, size_t count,
                            const RepresentativeOptions& options);

// The color of the representative with that geometry: Eq. 9 seeded by options.seed and
// collapse_id, or the mean color.
void representativeColor(float out_c[3], RepresentativeInfo* info, const SurfelArrays& s, const uint32_t* members,
                         size_t count, const float p[3], const float n[3], float r,
                         const RepresentativeOptions& options, uint64_t collapse_id);

// The full representative of `members` (representativeGeometry, then representativeColor):
// writes position, normal, radius, color.
void computeRepresentative(float out_p[3], float out_n[3], float* out_r, float out_c[3], RepresentativeInfo* info,
                           const SurfelArrays& s, const uint32_t* members, size_t count,
                           const RepresentativeOptions& options, uint64_t collapse_id);

// Upper bound on the distance from any point of disk (q, m, rho) to disk (p, n, r).
float diskToDiskDistanceBound(const float q[3], const float m[3], float rho, const float p[3], const float n[3],
                              float r);

// SplitMix64 step (the generator behind every seeded choice of the simplifier).
inline uint64_t splitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace fas

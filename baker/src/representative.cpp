// Representative surfel of Section 5.1: area-weighted least-squares plane, Eq. 7 (position),
// Eq. 8 (radius; covering variant by default, paper-notes 4), normal sign (paper-notes 5),
// degenerate fits, Eq. 9 visibility color (paper-notes 6), and the per-node error bound.
// Everything runs in double, in member order, with a symmetric Jacobi eigen-solver, so results
// are reproducible bit for bit.

#include "fas/baker/representative.h"

#include <algorithm>
#include <cmath>

namespace fas {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct V3 {
  double x, y, z;
};
inline V3 load(const float* p) { return {p[0], p[1], p[2]}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline double len(V3 a) { return std::sqrt(dot(a, a)); }
inline void store(float* o, V3 a) {
  o[0] = float(a.x);
  o[1] = float(a.y);
  o[2] = float(a.z);
}

// Symmetric 3x3 eigen-decomposition by cyclic Jacobi. Eigenvalues ascending in w, vectors as
// columns of v (v[row][col]).
void eigenSymmetric3(double a[3][3], double w[3], double v[3][3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v[i][j] = i == j ? 1.0 : 0.0;
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  int idx[3] = {0, 1, 2};
  std::sort(idx, idx + 3, [&](int x, int y) { return a[x][x] != a[y][y] ? a[x][x] < a[y][y] : x < y; });
  double vv[3][3];
  for (int c = 0; c < 3; ++c) {
    w[c] = a[idx[c]][idx[c]];
    for (int r = 0; r < 3; ++r) vv[r][c] = v[r][idx[c]];
  }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v[r][c] = vv[r][c];
}

V3 weightedMeanNormal(const SurfelArrays& s, const uint32_t* members, size_t count) {
  V3 m{0, 0, 0};
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const double w = double(s.radii[j]) * s.radii[j];
    m = m + w * load(s.normals + 3 * size_t(j));
  }
  return m;
}

void tangentBasis(V3 n, V3& u, V3& v) {
  // Branchless-stable basis (Duff et al. 2017).
  const double sign = n.z >= 0 ? 1.0 : -1.0;
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  u = {1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x};
  v = {b, sign + n.y * n.y * a, -n.y};
}

}  // namespace

bool fitPlane(float out_point[3], float out_normal[3], const SurfelArrays& s, const uint32_t* members, size_t count,
              bool of_disks) {
  double wsum = 0.0;
  V3 c{0, 0, 0};
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const double w = double(s.radii[j]) * s.radii[j];
    wsum += w;
    c = c + w * load(s.positions + 3 * size_t(j));
  }
  c = (1.0 / wsum) * c;
  double cov[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const double w = double(s.radii[j]) * s.radii[j];
    const V3 d = load(s.positions + 3 * size_t(j)) - c;
    const double dv[3] = {d.x, d.y, d.z};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) cov[a][b] += w * dv[a] * dv[b];
    if (of_disks) {
      // The disk's own second moment about its center: r^2 / 4 along every direction in its
      // plane, none along its normal.
      const V3 nj = load(s.normals + 3 * size_t(j));
      const double nv[3] = {nj.x, nj.y, nj.z};
      const double q = w * double(s.radii[j]) * s.radii[j] * 0.25;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) cov[a][b] += q * ((a == b ? 1.0 : 0.0) - nv[a] * nv[b]);
    }
  }
  store(out_point, c);
  V3 mean_n = weightedMeanNormal(s, members, count);
  const double mean_len = len(mean_n);
  // No usable mean normal (opposed members): keep the first member's normal as the reference.
  if (!(mean_len > 1e-12)) mean_n = load(s.normals + 3 * size_t(members[0]));
  else mean_n = (1.0 / mean_len) * mean_n;

  double w[3], v[3][3];
  eigenSymmetric3(cov, w, v);
  const double scale = std::max(w[2], 0.0);
  V3 n;
  bool ok = true;
  if ((!of_disks && count < 3) || !(w[1] > 1e-9 * scale) || !(scale > 0.0)) {
    // Degenerate: all centers on a line (two members always are) or at one point, and no disk
    // extent to tell the planes through them apart. Any plane containing the line fits
    // exactly; take the one whose normal is closest to the mean normal.
    ok = false;
    const V3 t{v[0][2], v[1][2], v[2][2]};  // the line direction (largest eigenvector)
    V3 m = scale > 0.0 ? mean_n - dot(mean_n, t) * t : mean_n;
    const double ml = len(m);
    n = ml > 1e-6 ? (1.0 / ml) * m : mean_n;
  } else {
    n = {v[0][0], v[1][0], v[2][0]};
    n = (1.0 / len(n)) * n;
  }
  if (dot(n, mean_n) < 0.0) n = -1.0 * n;  // paper-notes 5: agree with the members
  store(out_normal, n);
  return ok;
}

void representativePosition(float out_p[3], const SurfelArrays& s, const uint32_t* members, size_t count,
                            const float plane_point[3], const float plane_normal[3]) {
  const V3 c = load(plane_point), n = load(plane_normal);
  double wsum = 0.0, asum = 0.0;
  V3 acc{0, 0, 0}, aacc{0, 0, 0};
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const V3 p = load(s.positions + 3 * size_t(j));
    const V3 pp = p - dot(p - c, n) * n;  // p'_j
    const double a = double(s.radii[j]) * s.radii[j];
    const double w = std::fabs(a * dot(load(s.normals + 3 * size_t(j)), n));  // |r_j^2 n_j . n_P|
    wsum += w;
    acc = acc + w * pp;
    asum += a;
    aacc = aacc + a * pp;
  }
  // All members perpendicular to the plane: Eq. 7 is 0/0; use the area-weighted mean instead.
  store(out_p, wsum > 1e-12 * asum ? (1.0 / wsum) * acc : (1.0 / asum) * aacc);
}

float representativeRadius(const SurfelArrays& s, const uint32_t* members, size_t count, const float p_in[3],
                           const float n_in[3], bool literal) {
  const V3 p = load(p_in), n = load(n_in);
  double r = 0.0;
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const V3 q = load(s.positions + 3 * size_t(j));
    const V3 qp = q - dot(q - p, n) * n;
    const double extent = literal ? std::fabs(s.radii[j] * dot(load(s.normals + 3 * size_t(j)), n)) : s.radii[j];
    r = std::max(r, len(qp - p) + extent);
  }
  return static_cast<float>(r);
}

void meanColor(float out_rgb[3], const SurfelArrays& s, const uint32_t* members, size_t count) {
  double wsum = 0.0, c[3] = {0, 0, 0};
  for (size_t k = 0; k < count; ++k) {
    const uint32_t j = members[k];
    const double w = double(s.radii[j]) * s.radii[j];
    wsum += w;
    for (int a = 0; a < 3; ++a) c[a] += w * s.colors[3 * size_t(j) + a];
  }
  for (int a = 0; a < 3; ++a) out_rgb[a] = static_cast<float>(c[a] / wsum);
}

void visibilityColor(float out_rgb[3], RepresentativeInfo* info, const SurfelArrays& s, const uint32_t* members,
                     size_t count, const float p_in[3], const float n_in[3], float r, uint64_t sample_seed) {
  const V3 p = load(p_in), n = load(n_in);
  double mean_area = 0.0;
  for (size_t k = 0; k < count; ++k) mean_area += double(s.radii[members[k]]) * s.radii[members[k]];
  mean_area /= double(count);
  const double want = mean_area > 0.0 ? std::ceil(kEq9SamplesPerMemberArea * double(r) * r / mean_area) : 0.0;
  const uint32_t samples =
      static_cast<uint32_t>(std::clamp(want, double(kEq9MinSamples), double(kEq9MaxSamples)));
  V3 u, v;
  tangentBasis(n, u, v);
  uint64_t state = sample_seed;
  double acc[3] = {0, 0, 0};
  uint32_t hits = 0;
  for (uint32_t m = 0; m < samples; ++m) {
    const double u1 = double(splitMix64(state) >> 11) * (1.0 / 9007199254740992.0);
    const double u2 = double(splitMix64(state) >> 11) * (1.0 / 9007199254740992.0);
    const double rad = double(r) * std::sqrt(u1), ang = 2.0 * kPi * u2;
    const V3 q = p + (rad * std::cos(ang)) * u + (rad * std::sin(ang)) * v;
    // Line q + t n; the viewer is far outside along +n, so the hit with the largest t is seen.
    double best_t = -INFINITY;
    int64_t best = -1;
    for (size_t k = 0; k < count; ++k) {
      const uint32_t j = members[k];
      const V3 nj = load(s.normals + 3 * size_t(j));
      const double denom = dot(n, nj);
      if (std::fabs(denom) < 1e-6) continue;  // line parallel to the member disk
      const V3 pj = load(s.positions + 3 * size_t(j));
      const double t = dot(pj - q, nj) / denom;
      const V3 x = q + t * n - pj;
      const double rj = s.radii[j];
      if (dot(x, x) < rj * rj && t > best_t) {
        best_t = t;
        best = int64_t(j);
      }
    }
    if (best >= 0) {  // b_m = 1
      ++hits;
      for (int a = 0; a < 3; ++a) acc[a] += s.colors[3 * size_t(best) + a];
    }
  }
  if (info) {
    info->eq9_samples += samples;
    info->eq9_hits += hits;
  }
  if (hits == 0) {
    meanColor(out_rgb, s, members, count);  // paper-notes 6: no sample hit
    return;
  }
  for (int a = 0; a < 3; ++a) out_rgb[a] = static_cast<float>(acc[a] / hits);
}

void representativeGeometry(float out_p[3], float out_n[3], float* out_r, RepresentativeInfo* info,
                            const SurfelArrays& s, const uint32_t* members, size_t count,
                            const RepresentativeOptions& options) {
  float c[3];
  const bool ok = fitPlane(c, out_n, s, members, count, options.plane_of_disks);
  if (info && !ok) info->degenerate_fit = true;
  representativePosition(out_p, s, members, count, c, out_n);
  *out_r = representativeRadius(s, members, count, out_p, out_n, options.literal_radius);
}

void representativeColor(float out_c[3], RepresentativeInfo* info, const SurfelArrays& s, const uint32_t* members,
                         size_t count, const float p[3], const float n[3], float r,
                         const RepresentativeOptions& options, uint64_t collapse_id) {
  if (options.visibility_color) {
    uint64_t seed_state = options.seed ^ (collapse_id * 0xd1b54a32d192ed03ull);
    const uint64_t sample_seed = splitMix64(seed_state);
    visibilityColor(out_c, info, s, members, count, p, n, r, sample_seed);
  } else {
    meanColor(out_c, s, members, count);
  }
}

void computeRepresentative(float out_p[3], float out_n[3], float* out_r, float out_c[3], RepresentativeInfo* info,
                           const SurfelArrays& s, const uint32_t* members, size_t count,
                           const RepresentativeOptions& options, uint64_t collapse_id) {
  representativeGeometry(out_p, out_n, out_r, info, s, members, count, options);
  representativeColor(out_c, info, s, members, count, out_p, out_n, *out_r, options, collapse_id);
}

float diskToDiskDistanceBound(const float q_in[3], const float m_in[3], float rho, const float p_in[3],
                              const float n_in[3], float r) {
  const V3 q = load(q_in), m = load(m_in), p = load(p_in), n = load(n_in);
  const V3 d = q - p;
  const double h0 = dot(d, n);
  const double tq = len(d - h0 * n);
  const double mn = dot(m, n);
  const double sin_mn = std::sqrt(std::max(0.0, 1.0 - mn * mn));
  // A point of the child disk: q + y with |y| <= rho, y orthogonal to m. Its height above the
  // parent plane is at most |h0| + rho * sin(angle(m, n)); its in-plane distance from p at most
  // tq + rho, of which everything beyond r lies outside the parent disk.
  const double h = std::fabs(h0) + double(rho) * sin_mn;
  const double out = std::max(0.0, tq + double(rho) - double(r));
  // Round up so the float bound stays conservative.
  return std::nextafter(static_cast<float>(std::sqrt(h * h + out * out)), INFINITY);
}

}  // namespace fas

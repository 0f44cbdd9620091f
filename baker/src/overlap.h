#pragma once
// The neighbor predicate of Section 3, in one place so that the grid, the brute-force reference
// and the simplifier evaluate exactly the same expression (double precision, strict '<').

namespace fas {

inline bool disksOverlap(const float* p, float r, const float* q, float s) {
  const double dx = double(p[0]) - double(q[0]), dy = double(p[1]) - double(q[1]), dz = double(p[2]) - double(q[2]);
  const double sum = double(r) + double(s);
  return dx * dx + dy * dy + dz * dz < sum * sum;
}

}  // namespace fas

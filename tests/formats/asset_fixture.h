#pragma once
// A small baked asset for the writer/reader tests: a colored torus, merged by the hand-built
// rounds forest (tests/baker/forest_fixture.h), baked into 4 levels.

#include "baker/forest_fixture.h"
#include "common/synthetic.h"
#include "fas/baker/bake.h"

namespace fas::test {

inline BakedAsset makeTestAsset(int nu = 24, int nv = 12, size_t levels = 4) {
  SurfelCloud s = makeTorus(nu, nv, 1.f, 0.3f);
  for (size_t i = 0; i < s.size(); ++i) {
    s.colors[3 * i] = float(i % 7) / 6.f;
    s.colors[3 * i + 1] = float(i % 3) / 2.f;
    s.colors[3 * i + 2] = 0.25f;
  }
  BakedAsset a;
  buildBakedAsset(a, makeRoundsForest(s), defaultLevelRatios(uint32_t(levels)));
  a.generator = "fas test";
  return a;
}

}  // namespace fas::test

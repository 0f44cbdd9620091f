#pragma once
// Optional hooks the baker's long stages call: progress for the CLI's stderr line, and a
// cancellation flag. The default context does nothing. Never printf from the baker.

#include <functional>

namespace fas {

struct Context {
  // Called with the stage name ("surfelize", "neighbors", "costs", "simplify", "levels") and
  // the fraction done in [0, 1]. Called at most a few hundred times per stage; may be empty.
  std::function<void(const char* stage, float fraction)> progress;

  void report(const char* stage, float fraction) const {
    if (progress) progress(stage, fraction);
  }
};

}  // namespace fas

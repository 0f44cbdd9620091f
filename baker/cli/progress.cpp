#include "progress.h"

void Progress::update(const char* name, float fraction, Clock::time_point now) {
  if (!enabled) return;
  const int p = int(fraction * 100.f + 0.5f);
  if (stage_ != name) {
    finish();
    stage_ = name;
    percent_ = -1;
    last_line_ = now;
    if (!tty) std::fprintf(out, "fas-bake: %s ...\n", name);
  }
  if (tty && p != percent_) std::fprintf(out, "\rfas-bake: %-10s %3d%%", name, p);
  if (!tty && std::chrono::duration<double>(now - last_line_).count() >= kLogInterval) {
    std::fprintf(out, "fas-bake: %s %d%%\n", name, p);
    last_line_ = now;
  }
  percent_ = p;
}

void Progress::finish() {
  if (!enabled || stage_.empty()) return;
  if (tty) std::fprintf(out, "\rfas-bake: %-10s done\n", stage_.c_str());
  stage_.clear();
}

#pragma once
// fas-bake's progress on stderr: on a terminal one line per stage, its percentage rewritten in
// place; in a log (a build farm's), a line when a stage begins and, while it runs, one every
// 10 s with its percentage, so a long bake never looks stalled and a short one stays a few
// lines.

#include <chrono>
#include <cstdio>
#include <string>

struct Progress {
  using Clock = std::chrono::steady_clock;
  static constexpr double kLogInterval = 10.0;  // seconds between a stage's lines in a log
  bool enabled = true;
  bool tty = false;
  std::FILE* out = stderr;

  void update(const char* name, float fraction) { update(name, fraction, Clock::now()); }
  // The same at a given time (tests).
  void update(const char* name, float fraction, Clock::time_point now);
  // Ends the current stage's line (a terminal's "done").
  void finish();

 private:
  std::string stage_;
  int percent_ = -1;
  Clock::time_point last_line_{};
};

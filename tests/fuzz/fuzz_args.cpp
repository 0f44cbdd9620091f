// libFuzzer target: the fas-bake command-line parser (parseBakeArgs, a pure function of argv).
// The input is split at NUL bytes into arguments after "fas-bake". What is checked: a parse
// that fails gives a one-line error without the "fas-bake: " prefix (main adds it); a parse
// that succeeds gives a mode with what it needs (Bake: input and a .gltf/.glb/.ply output;
// Info: an input) and a configuration inside its documented limits.
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "args.h"
#include "fas/baker/bake.h"
#include "fuzz_common.h"

namespace {

using fas::fuzz::broken;

// Case-insensitive, as extensions are (fileExtension lowers them: OUT.GLB is a GLB).
bool endsWith(const std::string& s, const char* tail) {
  const std::string t = tail;
  if (s.size() < t.size()) return false;
  for (size_t i = 0; i < t.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - t.size() + i])) != t[i]) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> args = {"fas-bake"};
  std::string current;
  for (size_t i = 0; i < size; ++i) {
    if (data[i] == 0) {
      args.push_back(current);
      current.clear();
    } else {
      current.push_back(char(data[i]));
    }
  }
  if (!current.empty() || size == 0) args.push_back(current);
  if (args.size() > 64) return 0;  // a command line, not a file
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);

  const fas::cli::ParseResult r = fas::cli::parseBakeArgs(int(args.size()), argv.data());
  if (!r.ok) {
    if (r.error.empty()) broken("failed parse without an error");
    if (r.error.find('\n') != std::string::npos) broken("usage error is more than one line", r.error);
    if (r.error.rfind("fas-bake: ", 0) == 0) broken("usage error carries the prefix main adds", r.error);
    return 0;
  }
  const fas::cli::ParsedArgs& a = r.args;
  switch (a.mode) {
    case fas::cli::Mode::Bake:
      if (a.input.empty() || a.output.empty()) broken("bake without input or output");
      if (!endsWith(a.output, ".gltf") && !endsWith(a.output, ".glb") && !endsWith(a.output, ".ply"))
        broken("bake output with an extension other than .gltf, .glb, .ply", a.output);
      break;
    case fas::cli::Mode::Info:
      if (a.input.empty()) broken("--info without input");
      break;
    case fas::cli::Mode::Help:
    case fas::cli::Mode::Version:
      break;
  }
  const char* reason = nullptr;
  if (!fas::validateLevelRatios(a.config.levels.ratios, &reason))
    broken("accepted level ratios that validateLevelRatios refuses:", reason ? reason : "");
  const float alpha = a.config.simplify.alpha;
  if (!(alpha >= 0.f && alpha <= 1.f)) broken("alpha outside [0, 1]");
  const float guard = a.config.simplify.coverage_guard_deg;
  if (!(guard >= 0.f && guard <= 180.f)) broken("coverage guard outside [0, 180] degrees");
  const float size_guard = a.config.simplify.size_guard;
  if (!(size_guard == 0.f || (size_guard >= 1.f && size_guard <= 1e6f))) broken("size guard neither 0 nor in [1, 1e6]");
  const float release = a.config.simplify.guard_release;
  if (!(release >= 0.f && release <= 16.f)) broken("guard release outside [0, 16]");
  const float release_below = a.config.simplify.guard_release_below;
  if (!(release_below > 0.f && release_below <= 1.f)) broken("guard release start outside (0, 1]");
  const float forced = a.config.simplify.forced_merge_deg;
  if (!(forced >= 0.f && forced <= 180.f)) broken("forced-merge limit outside [0, 180] degrees");
  const float forced_above = a.config.simplify.forced_merge_above;
  if (!(forced_above >= 0.f && forced_above < 1.f)) broken("forced-merge floor outside [0, 1)");
  if (!(a.config.levels.error_tolerance_px > 0) || !(a.config.levels.reference_viewport_px > 0))
    broken("level settings not > 0");
  if (fas::cli::bakeUsage() == nullptr) broken("no usage text");
  return 0;
}

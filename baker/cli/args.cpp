#include "args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "fas/formats/io.h"

namespace fas::cli {

const char* bakeUsage() {
  return "usage: fas-bake INPUT OUTPUT [options]\n"
         "       fas-bake --info INPUT [--json]\n"
         "\n"
         "Bakes a mesh or point set (PLY, PCD, glTF/GLB, OBJ) into a multi-level glTF point asset with\n"
         "the whole surfel hierarchy inside. OUTPUT's extension picks the format: .gltf (with a .bin\n"
         "beside it), .glb, or .ply (one PLY per level: NAME_lod0.ply ...).\n"
         "\n"
         "options:\n"
         "  --levels N         number of levels, 1..32; level i keeps 4^-i of the surfels (default 5)\n"
         "  --ratios R1,R2,..  explicit level ratios in (0, 1], strictly decreasing (overrides --levels)\n"
         "  --alpha A          geometry (1) versus color (0) fidelity, 0..1 (default 0.5)\n"
         "  --order fas|random collapse order: feature-adaptive cost (default) or seeded random\n"
         "  --coverage-guard D merge across more than D degrees of normal only when nothing else is\n"
         "                     left, 0..180, 0 = off as in the paper (default 60)\n"
         "  --size-guard K     merge into a disk over K times the rms radius of the current surfels\n"
         "                     only when nothing else is left, 0 = off as in the paper (default 4)\n"
         "  --guard-release F  let a merge the coverage guard held back go ahead once its disk is at\n"
         "                     most F times the rms radius of the current surfels, 0..16, 0 = off\n"
         "                     (default 0.5): the low levels do not run away (docs)\n"
         "  --guard-release-below R\n"
         "                     ... once at most R times the input's surfels are left, (0, 1]\n"
         "                     (default 0.1: the levels from 10% up are those of --guard-release 0)\n"
         "  --forced-merge-limit D\n"
         "                     a merge across the coverage guard that nothing else is left to\n"
         "                     precede and that would bend a disk more than D degrees takes only\n"
         "                     the surfels most aligned with its owner, 0..180, 0 = whole\n"
         "                     neighborhoods (default 90; the guard's 60 when such merges begin\n"
         "                     above 20% of the input, as noisy scans make them)\n"
         "  --forced-merge-above R\n"
         "                     ... while more than R times the input's surfels are left, [0, 1)\n"
         "                     (default 0.01: the levels down to 1%; the forest's top stays wide)\n"
         "  --plane-fit centers|disks\n"
         "                     the plane of a merged disk: through the merged surfels' centers\n"
         "                     (default) or of their whole disks, which tilts less on noisy scans\n"
         "  --seed S           seed of the random choices, an unsigned integer (default 1)\n"
         "  --reorder auto|always|never\n"
         "                     put the surfels in spatial (Morton) order before simplifying: by\n"
         "                     default only when the input's order is not spatially coherent (a\n"
         "                     shuffled file), which costs 1.4-1.8x the memory and 1.5-1.7x the time\n"
         "  --threads T        worker threads, 0 = all cores (default 0); output does not depend on it\n"
         "  --compress         EXT_meshopt_compression + KHR_mesh_quantization (glTF outputs)\n"
         "  --texture PNG      texture image for an OBJ without .mtl\n"
         "  --points           treat a mesh as a point set: its vertices only, normals and radii\n"
         "                     estimated as for a scan\n"
         "  --viewpoint X,Y,Z  sensor position of a single-view scan (e.g. 0,0,0 for a depth frame):\n"
         "                     estimated normals face it instead of being propagated; default: the\n"
         "                     one an organized PCD file records, 'none' to propagate anyway\n"
         "  --normal-neighbors K\n"
         "                     points whose plane gives an estimated normal, 3..256; default 16,\n"
         "                     48 when a quarter of the 16-point neighborhoods are exactly flat,\n"
         "                     144 when a quarter of the 48-point ones are too\n"
         "                     (quantized depth: a depth camera's points lie on flat depth steps)\n"
         "  --report FILE      write a JSON report (inputs, estimates, levels, timings, memory)\n"
         "  -q, --quiet        print nothing but errors\n"
         "  --info INPUT       print what is read and estimated from INPUT, without baking\n"
         "  --json             with --info: print JSON\n"
         "  -h, --help         print this help\n"
         "  --version          print the version\n"
         "\n"
         "exit codes: 0 success, 1 usage error, 2 input error, 3 output error, 4 internal error\n";
}

namespace {

bool parseUnsigned(std::string_view s, uint64_t max, uint64_t& out) {
  if (s.empty() || s.size() > 20) return false;
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    const uint64_t d = uint64_t(c - '0');
    if (v > (max - d) / 10) return false;
    v = v * 10 + d;
  }
  out = v;
  return true;
}

bool parseDouble(const std::string& s, double& out) {
  if (s.empty() || s.size() > 64) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  // strtod accepts hex floats and leading spaces; only plain decimal numbers are wanted here.
  for (char c : s)
    if (!((c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')) return false;
  out = v;
  return true;
}

// An argument as it appears in a message: in quotes, control characters as \xNN (so the message
// stays one line whatever argv holds), cut after 80 bytes.
std::string quoted(std::string_view s) {
  static const char* hex = "0123456789abcdef";
  std::string q = "\"";
  for (size_t i = 0; i < s.size(); ++i) {
    if (i == 80) {
      q += "...";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f || c == '"' || c == '\\') {
      q += "\\x";
      q += hex[c >> 4];
      q += hex[c & 15];
    } else {
      q += char(c);
    }
  }
  return q + "\"";
}

}  // namespace

ParseResult parseBakeArgs(int argc, const char* const* argv) {
  ParseResult r;
  ParsedArgs& a = r.args;
  a.config = defaultBakeConfig();
  auto fail = [&](std::string message) {
    r.ok = false;
    r.error = std::move(message);
    return r;
  };

  std::vector<std::string> positional;
  bool info = false, help = false, version = false, levels_given = false, ratios_given = false;
  uint64_t levels = 5;
  bool options_done = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i] ? argv[i] : "";
    if (options_done || arg.empty() || arg[0] != '-' || arg == "-") {
      positional.push_back(arg);
      continue;
    }
    if (arg == "--") {
      options_done = true;
      continue;
    }
    std::string name = arg, value;
    bool has_value = false;
    if (arg.rfind("--", 0) == 0) {
      const size_t eq = arg.find('=');
      if (eq != std::string::npos) {
        name = arg.substr(0, eq);
        value = arg.substr(eq + 1);
        has_value = true;
      }
    }
    const bool takes_value = name == "--levels" || name == "--ratios" || name == "--alpha" || name == "--order" ||
                             name == "--coverage-guard" || name == "--size-guard" || name == "--guard-release" ||
                             name == "--guard-release-below" || name == "--forced-merge-limit" ||
                             name == "--forced-merge-above" ||
                             name == "--seed" || name == "--threads" || name == "--texture" || name == "--report" ||
                             name == "--viewpoint" || name == "--plane-fit" || name == "--normal-neighbors" ||
                             name == "--reorder";
    const bool is_flag = name == "--compress" || name == "-q" || name == "--quiet" || name == "--json" ||
                         name == "--info" || name == "--points" || name == "-h" || name == "--help" || name == "--version";
    if (!takes_value && !is_flag) return fail("unknown option " + quoted(name));
    if (is_flag && has_value) return fail(name + " takes no value");
    if (takes_value && !has_value) {
      if (i + 1 >= argc || !argv[i + 1]) return fail(name + " needs a value");
      value = argv[++i];
      has_value = true;
    }
    if (name == "--levels") {
      if (!parseUnsigned(value, 1000, levels) || levels < 1 || levels > 32)
        return fail("--levels: expected an integer from 1 to 32, got " + quoted(value));
      levels_given = true;
    } else if (name == "--ratios") {
      std::vector<double> ratios;
      size_t start = 0;
      while (true) {
        const size_t comma = value.find(',', start);
        const std::string item = value.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        double v = 0;
        if (!parseDouble(item, v)) return fail("--ratios: " + quoted(item) + " is not a number");
        ratios.push_back(v);
        if (comma == std::string::npos) break;
        start = comma + 1;
        if (ratios.size() > 32) break;
      }
      const char* why = nullptr;
      if (!validateLevelRatios(ratios, &why)) return fail(std::string("--ratios: ") + why);
      a.config.levels.ratios = ratios;
      ratios_given = true;
    } else if (name == "--alpha") {
      double v = 0;
      if (!parseDouble(value, v) || v < 0.0 || v > 1.0)
        return fail("--alpha: expected a number from 0 to 1, got " + quoted(value));
      a.config.simplify.alpha = float(v);
    } else if (name == "--coverage-guard") {
      double v = 0;
      if (!parseDouble(value, v) || v < 0.0 || v > 180.0)
        return fail("--coverage-guard: expected degrees from 0 to 180, got " + quoted(value));
      a.config.simplify.coverage_guard_deg = float(v);
    } else if (name == "--size-guard") {
      double v = 0;
      if (!parseDouble(value, v) || !(v == 0.0 || (v >= 1.0 && v <= 1e6)))
        return fail("--size-guard: expected 0 (off) or a factor from 1 to 1e6, got " + quoted(value));
      a.config.simplify.size_guard = float(v);
    } else if (name == "--guard-release") {
      double v = 0;
      if (!parseDouble(value, v) || v < 0.0 || v > 16.0)
        return fail("--guard-release: expected a factor from 0 (off) to 16, got " + quoted(value));
      a.config.simplify.guard_release = float(v);
    } else if (name == "--guard-release-below") {
      double v = 0;
      if (!parseDouble(value, v) || !(v > 0.0 && v <= 1.0))
        return fail("--guard-release-below: expected a fraction of the input count in (0, 1], got " + quoted(value));
      a.config.simplify.guard_release_below = float(v);
    } else if (name == "--forced-merge-limit") {
      double v = 0;
      if (!parseDouble(value, v) || v < 0.0 || v > 180.0)
        return fail("--forced-merge-limit: expected degrees from 0 (whole merges) to 180, got " + quoted(value));
      a.config.simplify.forced_merge_deg = float(v);
      a.config.simplify.early_forced_above = 1.f;  // the limit asked for, early forced merges too
    } else if (name == "--forced-merge-above") {
      double v = 0;
      if (!parseDouble(value, v) || !(v >= 0.0 && v < 1.0))
        return fail("--forced-merge-above: expected a fraction of the input count in [0, 1), got " + quoted(value));
      a.config.simplify.forced_merge_above = float(v);
    } else if (name == "--order") {
      if (value == "fas") a.config.simplify.order = CollapseOrder::Cost;
      else if (value == "random") a.config.simplify.order = CollapseOrder::Random;
      else return fail("--order: expected \"fas\" or \"random\", got " + quoted(value));
    } else if (name == "--plane-fit") {
      if (value == "centers") a.config.simplify.plane_of_disks = false;
      else if (value == "disks") a.config.simplify.plane_of_disks = true;
      else return fail("--plane-fit: expected \"centers\" or \"disks\", got " + quoted(value));
    } else if (name == "--reorder") {
      if (value == "auto") a.config.reorder = SpatialReorder::Auto;
      else if (value == "always") a.config.reorder = SpatialReorder::Always;
      else if (value == "never") a.config.reorder = SpatialReorder::Never;
      else return fail("--reorder: expected \"auto\", \"always\" or \"never\", got " + quoted(value));
    } else if (name == "--seed") {
      uint64_t v = 0;
      if (!parseUnsigned(value, UINT64_MAX, v)) return fail("--seed: expected an unsigned integer, got " + quoted(value));
      a.config.simplify.seed = v;
    } else if (name == "--threads") {
      uint64_t v = 0;
      if (!parseUnsigned(value, 4096, v)) return fail("--threads: expected an integer from 0 to 4096, got " + quoted(value));
      a.config.threads = uint32_t(v);
    } else if (name == "--texture") {
      if (value.empty()) return fail("--texture: empty path");
      a.texture = value;
    } else if (name == "--viewpoint" && value == "none") {
      a.config.surfelize.has_viewpoint = false;
      a.config.surfelize.use_model_viewpoint = false;
    } else if (name == "--viewpoint") {
      double xyz[3];
      size_t start = 0;
      int k = 0;
      for (; k < 3; ++k) {
        const size_t comma = value.find(',', start);
        if ((comma == std::string::npos) != (k == 2)) break;
        const std::string item = value.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (!parseDouble(item, xyz[k]) || !(std::fabs(xyz[k]) <= 3.0e38)) break;
        start = comma + 1;
      }
      if (k != 3) return fail("--viewpoint: expected three numbers X,Y,Z or 'none', got " + quoted(value));
      a.config.surfelize.has_viewpoint = true;
      for (int c = 0; c < 3; ++c) a.config.surfelize.viewpoint[c] = float(xyz[c]);
    } else if (name == "--normal-neighbors") {
      uint64_t v = 0;
      if (!parseUnsigned(value, 1000, v) || v < 3 || v > 256)
        return fail("--normal-neighbors: expected an integer from 3 to 256, got " + quoted(value));
      a.config.surfelize.normal_neighbors = uint32_t(v);
      a.config.surfelize.widen_flat_normals = false;  // an explicit choice is kept
    } else if (name == "--points") {
      a.config.surfelize.ignore_triangles = true;
    } else if (name == "--report") {
      if (value.empty()) return fail("--report: empty path");
      a.report_path = value;
    } else if (name == "--compress") {
      a.config.compress = true;
    } else if (name == "-q" || name == "--quiet") {
      a.quiet = true;
    } else if (name == "--json") {
      a.json = true;
    } else if (name == "--info") {
      info = true;
    } else if (name == "-h" || name == "--help") {
      help = true;
    } else if (name == "--version") {
      version = true;
    }
  }

  if (help) {
    a.mode = Mode::Help;
    r.ok = true;
    return r;
  }
  if (version) {
    a.mode = Mode::Version;
    r.ok = true;
    return r;
  }
  if (ratios_given && levels_given && levels != a.config.levels.ratios.size())
    return fail("--levels " + std::to_string(levels) + " disagrees with the " +
                std::to_string(a.config.levels.ratios.size()) + " values of --ratios");
  if (!ratios_given) a.config.levels.ratios = defaultLevelRatios(uint32_t(levels));

  if (info) {
    if (positional.size() != 1) return fail("--info needs exactly one INPUT");
    if (positional[0].empty()) return fail("empty file name");
    if (!a.report_path.empty() || a.config.compress) return fail("--report and --compress need a bake, not --info");
    a.mode = Mode::Info;
    a.input = positional[0];
    r.ok = true;
    return r;
  }
  if (a.json) return fail("--json only goes with --info");
  if (positional.size() < 2) return fail(positional.empty() ? "missing INPUT and OUTPUT (see --help)" : "missing OUTPUT");
  if (positional.size() > 2) return fail("unexpected argument " + quoted(positional[2]));
  a.mode = Mode::Bake;
  a.input = positional[0];
  a.output = positional[1];
  if (a.input.empty() || a.output.empty()) return fail("empty file name");
  const std::string ext = fileExtension(a.output);
  if (ext != ".gltf" && ext != ".glb" && ext != ".ply")
    return fail("OUTPUT " + quoted(a.output) + " must end in .gltf, .glb or .ply");
  if (a.config.compress && ext == ".ply") return fail("--compress applies to .gltf and .glb outputs only");
  r.ok = true;
  return r;
}

}  // namespace fas::cli

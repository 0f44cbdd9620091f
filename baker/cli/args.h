#pragma once
// Command line of fas-bake, parsed without any IO: parseBakeArgs is a pure function of argv, so
// it is unit-tested and fuzzed directly. main.cpp does the IO.
//
//   fas-bake INPUT OUTPUT [--levels N] [--ratios R1,R2,...] [--alpha A] [--order fas|random]
//            [--seed S] [--threads T] [--compress] [--texture PNG] [--report FILE.json] [-q]
//   fas-bake --info INPUT [--json] [--texture PNG] [--threads T]
//   fas-bake --help | --version
//
// Values may follow as the next argument or after '=' (--levels=5). "--" ends the options.

#include <string>

#include "fas/baker/bake.h"

namespace fas::cli {

enum class Mode { Bake, Info, Help, Version };

struct ParsedArgs {
  Mode mode = Mode::Bake;
  std::string input;
  std::string output;       // Bake only; its extension is .gltf, .glb or .ply (checked)
  std::string texture;      // --texture: image for an OBJ without .mtl
  std::string report_path;  // --report: JSON report file ("" = none)
  bool quiet = false;       // -q: nothing on stderr but errors
  bool json = false;        // --info --json
  BakeConfig config;        // defaultBakeConfig() with the flags applied
};

struct ParseResult {
  bool ok = false;
  ParsedArgs args;
  std::string error;  // usage problem, one line without the "fas-bake: " prefix
};

ParseResult parseBakeArgs(int argc, const char* const* argv);

// The --help text.
const char* bakeUsage();

}  // namespace fas::cli

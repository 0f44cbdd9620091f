#pragma once
// What fas-bake prints and writes about a run: the --info text and JSON, and the --report JSON.
// Pure formatting: no IO here.

#include <string>
#include <vector>

#include "fas/baker/bake.h"
#include "fas/data/model.h"
#include "fas/formats/io.h"
#include "args.h"

namespace fas::cli {

struct RunTimes {
  double read = 0, write = 0, total = 0;  // [Units] s
};

// --info: what was read and what surfelization estimated.
std::string infoText(const std::string& input, const ReadReport& read, const SurfelizeReport& surfels);
std::string infoJson(const std::string& input, const ReadReport& read, const SurfelizeReport& surfels);

// --report: input, estimates, options, levels, timings, peak memory and output files.
std::string bakeReportJson(const ParsedArgs& args, const ReadReport& read, const BakeStats& stats,
                           const BakedAsset& asset, const std::vector<OutputFile>& files,
                           const RunTimes& times, uint64_t peak_rss_bytes);

}  // namespace fas::cli

// fas-bake: argv -> BakeConfig -> readModel -> bake -> asset writer. All IO of the tool is
// here; parsing is in args.cpp (pure) and formatting in report.cpp (pure).
//
// Exit codes: 0 success, 1 usage error, 2 input error, 3 output error, 4 internal error (out of
// memory). Errors are one line on stderr: "fas-bake: <file>: <problem>".
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <utility>

#include "args.h"
#include "fas/baker/bake.h"
#include "fas/baker/version.h"
#include "fas/formats/asset_writer.h"
#include "fas/formats/io.h"
#include "fas/formats/model_reader.h"
#include "progress.h"
#include "report.h"

namespace {

constexpr int kExitUsage = 1, kExitInput = 2, kExitOutput = 3, kExitInternal = 4;

int error(int code, const std::string& message) {
  std::fprintf(stderr, "fas-bake: %s\n", message.c_str());
  return code;
}

std::string directoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// Fails early, before a long bake, when a file cannot be created where it is to go.
bool checkWritableDir(const std::string& path, std::string& message) {
  const std::string dir = directoryOf(path);
  struct stat st;
  if (stat(dir.c_str(), &st) != 0) {
    message = path + ": directory " + dir + " does not exist";
    return false;
  }
  if (!S_ISDIR(st.st_mode)) {
    message = path + ": " + dir + " is not a directory";
    return false;
  }
  if (access(dir.c_str(), W_OK) != 0) {
    message = path + ": directory " + dir + " is not writable";
    return false;
  }
  return true;
}

uint64_t peakRssBytes() {
  struct rusage ru;
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return uint64_t(ru.ru_maxrss) * 1024;  // Linux reports KiB
}

int run(int argc, char** argv) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };

  const fas::cli::ParseResult parsed = fas::cli::parseBakeArgs(argc, argv);
  if (!parsed.ok) return error(kExitUsage, parsed.error + " (see fas-bake --help)");
  const fas::cli::ParsedArgs& args = parsed.args;
  if (args.mode == fas::cli::Mode::Help) {
    std::fputs(fas::cli::bakeUsage(), stdout);
    return 0;
  }
  if (args.mode == fas::cli::Mode::Version) {
    std::printf("fas-bake %s\n", fas::versionString());
    return 0;
  }

  Progress progress;
  progress.enabled = !args.quiet;
  progress.tty = isatty(STDERR_FILENO) != 0;
  fas::Context context;
  context.progress = [&](const char* stage, float fraction) { progress.update(stage, fraction); };

  std::string message;
  if (args.mode == fas::cli::Mode::Bake) {
    if (!checkWritableDir(args.output, message)) return error(kExitOutput, message);
    if (!args.report_path.empty() && !checkWritableDir(args.report_path, message)) return error(kExitOutput, message);
  }

  fas::InputModel model;
  fas::ReadReport read;
  fas::ReadOptions read_options;
  read_options.texture_path = args.texture;
  progress.update("read", 0.f);
  const auto t_read = Clock::now();
  if (!fas::readModel(args.input, read_options, model, read, message)) {
    progress.finish();
    return error(kExitInput, message);
  }
  const double seconds_read = since(t_read);
  progress.update("read", 1.f);
  if (model.vertexCount() == 0) {
    progress.finish();
    return error(kExitInput, args.input + ": no points or triangles to bake");
  }

  if (args.mode == fas::cli::Mode::Info) {
    fas::SurfelCloud cloud;
    fas::SurfelizeReport surfels;
    fas::SurfelizeOptions options = args.config.surfelize;
    options.threads = args.config.threads;
    fas::surfelize(cloud, surfels, model, options, &context);
    progress.finish();
    const std::string text = args.json ? fas::cli::infoJson(args.input, read, surfels)
                                       : fas::cli::infoText(args.input, read, surfels);
    std::fputs(text.c_str(), stdout);
    return 0;
  }

  fas::BakedAsset asset;
  fas::BakeStats stats;
  fas::bake(asset, stats, std::move(model), args.config, &context);  // frees the model after surfelize
  if (asset.leaf_count == 0) {
    progress.finish();
    return error(kExitInput, args.input + ": no surfels (every triangle is degenerate)");
  }
  asset.generator = std::string("fas-bake ") + fas::versionString();

  progress.update("write", 0.f);
  const auto t_write = Clock::now();
  fas::AssetWriteOptions write_options;
  write_options.compress = args.config.compress;
  std::vector<fas::OutputFile> files;
  if (!fas::buildAssetFilesStreamed(files, asset, args.output, write_options, message) ||
      !fas::writeFilesAtomic(files, message)) {
    progress.finish();
    return error(kExitOutput, message);
  }
  const double seconds_write = since(t_write);
  progress.update("write", 1.f);
  progress.finish();

  if (!args.report_path.empty()) {
    fas::cli::RunTimes times;
    times.read = seconds_read;
    times.write = seconds_write;
    times.total = since(start);
    const std::string json = fas::cli::bakeReportJson(args, read, stats, asset, files, times, peakRssBytes());
    if (!fas::writeFileAtomic(args.report_path, json.data(), json.size(), message)) return error(kExitOutput, message);
  }
  if (!args.quiet) {
    uint64_t bytes = 0;
    for (const auto& f : files) bytes += f.size();
    std::string counts;
    for (const auto& l : asset.levels) counts += (counts.empty() ? "" : ", ") + std::to_string(l.nodes.size());
    std::fprintf(stderr, "fas-bake: wrote %s: %zu levels (%s surfels), %llu bytes, %.1f s\n", args.output.c_str(),
                 asset.levels.size(), counts.c_str(), (unsigned long long)bytes, since(start));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc&) {
    return error(kExitInternal, "out of memory");
  } catch (const std::exception& e) {
    return error(kExitInternal, std::string("internal error: ") + e.what());
  }
}

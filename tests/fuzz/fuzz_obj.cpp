// libFuzzer target: the OBJ reader (readObj). readObj reads a path, so each input is written to
// a file in a private temporary folder (under $TMPDIR, /dev/shm when there is one), which also
// holds nothing else: an mtllib or map_Kd naming a neighbour finds nothing, but absolute names
// (/dev/zero, /proc/...) reach the real file system, which is part of what is tested.
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fas/formats/obj.h"
#include "fuzz_common.h"

namespace {

std::string g_dir;
std::string g_path;

void removeDir() {
  std::remove(g_path.c_str());
  rmdir(g_dir.c_str());
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* env = std::getenv("TMPDIR");
  struct stat st;
  std::string base = env && *env ? env : (stat("/dev/shm", &st) == 0 ? "/dev/shm" : "/tmp");
  std::string templ = base + "/fas-fuzz-obj-XXXXXX";
  if (!mkdtemp(templ.data())) {
    std::perror("fuzz_obj: mkdtemp");
    std::abort();
  }
  g_dir = templ;
  g_path = g_dir + "/in.obj";
  std::atexit(removeDir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FILE* f = std::fopen(g_path.c_str(), "wb");
  if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
    std::perror("fuzz_obj: cannot write the input file");
    std::abort();
  }
  fas::InputModel model;
  fas::ReadReport report;
  std::string error;
  const bool ok = fas::readObj(g_path, "", model, report, error);
  fas::fuzz::checkResult(ok, model, error, g_path);
  return 0;
}

#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "fas/formats/io.h"

namespace {
std::string tempDir() {
  char tmpl[] = "/tmp/fas_test_io_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  return tmpl;
}
}  // namespace

TEST_CASE("readFileBytes") {
  const std::string dir = tempDir();
  std::vector<uint8_t> bytes;
  std::string error;

  SECTION("a missing file is an error naming the file") {
    REQUIRE_FALSE(fas::readFileBytes(dir + "/missing.ply", bytes, error));
    REQUIRE(error.find(dir + "/missing.ply: ") == 0);
  }
  SECTION("a directory is an error saying so") {
    REQUIRE_FALSE(fas::readFileBytes(dir, bytes, error));
    REQUIRE(error == dir + ": is a directory, not a file");
  }
  SECTION("a written file reads back byte for byte") {
    const std::string path = dir + "/a.bin";
    const uint8_t data[] = {0, 1, 2, 255};
    REQUIRE(fas::writeFileAtomic(path, data, sizeof(data), error));
    REQUIRE(fas::readFileBytes(path, bytes, error));
    REQUIRE(bytes == std::vector<uint8_t>(data, data + 4));
    std::remove(path.c_str());
  }
  rmdir(dir.c_str());
}

TEST_CASE("writeFilesAtomic leaves nothing behind when it cannot write") {
  std::string error;
  fas::OutputFile f{"/nonexistent-dir/out.gltf", {1, 2, 3}};
  REQUIRE_FALSE(fas::writeFilesAtomic({f}, error));
  REQUIRE(error.find("/nonexistent-dir/out.gltf: cannot write output") == 0);
}

TEST_CASE("fileExtension is lower case and ignores dots in folders") {
  REQUIRE(fas::fileExtension("a/b.PLY") == ".ply");
  REQUIRE(fas::fileExtension("a.d/b") == "");
  REQUIRE(fas::fileExtension("x.gltf") == ".gltf");
}

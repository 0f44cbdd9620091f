#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <new>
#include <string>

#include "common/scratch_dir.h"
#include "fas/formats/io.h"

TEST_CASE("readFileBytes") {
  const fas::test::ScratchDir scratch("fas_test_io");
  const std::string& dir = scratch.path();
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
  }
}

TEST_CASE("writeFilesAtomic leaves nothing behind when it cannot write") {
  std::string error;
  fas::OutputFile f{"/nonexistent-dir/out.gltf", {1, 2, 3}};
  REQUIRE_FALSE(fas::writeFilesAtomic({f}, error));
  REQUIRE(error.find("/nonexistent-dir/out.gltf: cannot write output") == 0);
}

TEST_CASE("writeFilesAtomic writes a streamed part after the bytes and the tail") {
  const fas::test::ScratchDir scratch("fas_test_io");
  const std::string& dir = scratch.path();
  const std::string path = dir + "/s.bin";
  std::string error;
  fas::OutputFile f{path, {1, 2}, {3}};
  f.stream_size = 5;
  auto pieces = [](const fas::ByteWriter& write) {
    const uint8_t a[] = {4, 5}, b[] = {6, 7, 8};
    return write(a, 2) && write(b, 0) && write(b, 3);
  };
  std::vector<uint8_t> bytes;
  SECTION("in as many pieces as the stream writes") {
    f.stream = pieces;
    REQUIRE(f.size() == 8);
    REQUIRE(fas::writeFilesAtomic({f}, error));
    REQUIRE(fas::readFileBytes(path, bytes, error));
    REQUIRE(bytes == std::vector<uint8_t>{1, 2, 3, 4, 5, 6, 7, 8});
    std::remove(path.c_str());
  }
  SECTION("a stream that produces other than the announced size fails and leaves nothing") {
    f.stream = pieces;
    f.stream_size = 6;
    REQUIRE_FALSE(fas::writeFilesAtomic({f}, error));
    REQUIRE(error == path + ": write failed (8 bytes produced, 9 announced)");
    REQUIRE_FALSE(fas::readFileBytes(path, bytes, error));
  }
  SECTION("a stream that fails fails the write and leaves nothing") {
    f.stream = [](const fas::ByteWriter& write) {
      const uint8_t a[] = {4, 5};
      return write(a, 2) && false;
    };
    f.stream_size = 2;
    REQUIRE_FALSE(fas::writeFilesAtomic({f}, error));
    REQUIRE(error == path + ": write failed (its data could not be produced)");
    REQUIRE_FALSE(fas::readFileBytes(path, bytes, error));
  }
  SECTION("a stream that throws leaves no file, not even a temporary one") {
    f.stream = [](const fas::ByteWriter& write) -> bool {
      const uint8_t a[] = {4, 5};
      write(a, 2);
      throw std::bad_alloc();
    };
    REQUIRE_THROWS_AS(fas::writeFilesAtomic({f}, error), std::bad_alloc);
  }
  // Every section leaves the folder empty (the first removes its output): no temporary files.
  REQUIRE(std::filesystem::is_empty(dir));
}

TEST_CASE("fileExtension is lower case and ignores dots in folders") {
  REQUIRE(fas::fileExtension("a/b.PLY") == ".ply");
  REQUIRE(fas::fileExtension("a.d/b") == "");
  REQUIRE(fas::fileExtension("x.gltf") == ".gltf");
}

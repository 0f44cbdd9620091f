#pragma once
// Paths of the real public models beside the checkout (../shared/data). Tests that need them
// skip with a message when the folder is absent.

#include <sys/stat.h>

#include <string>

#include <catch2/catch.hpp>

namespace fas::test {

inline std::string dataPath(const std::string& relative) {
  return std::string(FAS_DATA_DIR) + "/" + relative;
}

inline bool fileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

}  // namespace fas::test

// Skips the rest of the test case (passes with a warning) when the data file is absent.
#define FAS_REQUIRE_DATA(relative)                                                  \
  do {                                                                              \
    if (!::fas::test::fileExists(::fas::test::dataPath(relative))) {                \
      WARN("skipped: test data not found: " << ::fas::test::dataPath(relative));    \
      return;                                                                       \
    }                                                                               \
  } while (0)

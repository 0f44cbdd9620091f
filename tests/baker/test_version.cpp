#include <catch2/catch.hpp>

#include <cstring>

#include "fas/baker/version.h"

TEST_CASE("versionString names the product and a dotted version") {
  const char* v = fas::versionString();
  REQUIRE(std::strncmp(v, "fas ", 4) == 0);
  REQUIRE(std::strchr(v + 4, '.') != nullptr);
}

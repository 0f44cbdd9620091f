#include <catch2/catch.hpp>

extern "C" int fasCApiCheck(void);

TEST_CASE("C API") {
  SECTION("validation, cuts, coherent cuts and levels work from C") {
    // Non-zero is the line in test_c_api.c of the first failed check.
    REQUIRE(fasCApiCheck() == 0);
  }
}

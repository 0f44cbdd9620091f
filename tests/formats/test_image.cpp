#include <catch2/catch.hpp>

#include <stb_image_write.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "common/scratch_dir.h"
#include "fas/formats/image.h"

using Catch::Matchers::EndsWith;
using Catch::Matchers::StartsWith;

namespace {

void appendTo(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
}

// 3x2 RGBA, rows top to bottom, every texel different.
const std::vector<uint8_t> kRgba = {255, 0,   0,  255, 0,   255, 0,   200, 0,  0,  255, 100,
                                    10,  20,  30, 0,   128, 128, 128, 255, 1,  2,  3,   4};

}  // namespace

TEST_CASE("decodeImage") {
  fas::Image image;
  std::string error;
  std::vector<uint8_t> png;

  SECTION("an RGBA PNG encoded in memory decodes to the same bytes") {
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, png, error));
    REQUIRE(fas::decodeImage(png.data(), png.size(), "mem.png", image, error));
    CHECK(image.width == 3);
    CHECK(image.height == 2);
    CHECK(image.rgba == kRgba);
  }
  SECTION("an RGB PNG decodes with an opaque alpha") {
    const uint8_t rgb[6] = {1, 2, 3, 250, 251, 252};
    REQUIRE(fas::encodePng(rgb, 2, 1, 3, png, error));
    REQUIRE(fas::decodeImage(png.data(), png.size(), "mem.png", image, error));
    CHECK(image.rgba == std::vector<uint8_t>{1, 2, 3, 255, 250, 251, 252, 255});
  }
  SECTION("a grayscale PNG expands to r = g = b") {
    const uint8_t gray[2] = {7, 200};
    REQUIRE(stbi_write_png_to_func(appendTo, &png, 2, 1, 1, gray, 2));
    REQUIRE(fas::decodeImage(png.data(), png.size(), "mem.png", image, error));
    CHECK(image.rgba == std::vector<uint8_t>{7, 7, 7, 255, 200, 200, 200, 255});
  }
  SECTION("a JPEG decodes to RGBA close to its source color") {
    std::vector<uint8_t> rgb(8 * 8 * 3);
    for (size_t i = 0; i < 64; ++i) {
      rgb[3 * i] = 200;
      rgb[3 * i + 1] = 100;
      rgb[3 * i + 2] = 50;
    }
    std::vector<uint8_t> jpg;
    REQUIRE(stbi_write_jpg_to_func(appendTo, &jpg, 8, 8, 3, rgb.data(), 95));
    REQUIRE(fas::decodeImage(jpg.data(), jpg.size(), "mem.jpg", image, error));
    REQUIRE(image.width == 8);
    REQUIRE(image.height == 8);
    for (size_t i = 0; i < 64; ++i) {
      CHECK(std::abs(int(image.rgba[4 * i]) - 200) <= 3);
      CHECK(std::abs(int(image.rgba[4 * i + 1]) - 100) <= 3);
      CHECK(std::abs(int(image.rgba[4 * i + 2]) - 50) <= 3);
      CHECK(image.rgba[4 * i + 3] == 255);
    }
  }
  SECTION("bytes that are no image are an error naming the input") {
    const std::string text = "definitely not an image";
    REQUIRE_FALSE(fas::decodeImage(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "x.png", image, error));
    CHECK_THAT(error, StartsWith("x.png: cannot decode image ("));
    CHECK(image.rgba.empty());
  }
  SECTION("a truncated PNG is an error") {
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, png, error));
    png.resize(png.size() / 2);
    REQUIRE_FALSE(fas::decodeImage(png.data(), png.size(), "x.png", image, error));
    CHECK_THAT(error, StartsWith("x.png: PNG chunk IDAT declares "));
    CHECK_THAT(error, EndsWith(" remain (truncated)"));
  }
  SECTION("a PNG chunk declaring more bytes than the file holds is refused before stb reads it") {
    // stb grows its buffer to the declared IDAT length first (a 1.9 GB allocation, fuzz_gltf).
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, png, error));
    const std::vector<uint8_t> idat = {'I', 'D', 'A', 'T'};
    const auto at = std::search(png.begin(), png.end(), idat.begin(), idat.end()) - png.begin() - 4;
    png[size_t(at)] = 0x71, png[size_t(at) + 1] = 0xe0, png[size_t(at) + 2] = 0x00, png[size_t(at) + 3] = 0x10;
    REQUIRE_FALSE(fas::decodeImage(png.data(), png.size(), "x.png", image, error));
    CHECK_THAT(error, StartsWith("x.png: PNG chunk IDAT declares 1910505488 bytes but only "));
    CHECK(image.rgba.empty());
  }
  SECTION("a PNG header claiming 20000 x 20000 texels is refused before decoding") {
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, png, error));
    // IHDR width and height: big-endian at bytes 16..23.
    const uint8_t size[4] = {0x00, 0x00, 0x4e, 0x20};  // 20000
    std::copy(size, size + 4, png.begin() + 16);
    std::copy(size, size + 4, png.begin() + 20);
    REQUIRE_FALSE(fas::decodeImage(png.data(), png.size(), "x.png", image, error));
    CHECK(error == "x.png: image is 20000x20000, larger than the supported 16384x16384");
  }
  SECTION("no bytes is an error") {
    REQUIRE_FALSE(fas::decodeImage(nullptr, 0, "x.png", image, error));
    CHECK(error == "x.png: cannot decode image (no data)");
  }
}

TEST_CASE("encodePng of an RGB8 or RGBA8 pixel buffer") {
  std::vector<uint8_t> a, b;
  std::string error;

  SECTION("the same pixels give the same bytes") {
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, a, error));
    REQUIRE(fas::encodePng(kRgba.data(), 3, 2, 4, b, error));
    CHECK(a == b);
    CHECK(std::vector<uint8_t>(a.begin(), a.begin() + 8) ==
          std::vector<uint8_t>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'});
  }
  SECTION("bad arguments are refused") {
    CHECK_FALSE(fas::encodePng(kRgba.data(), 0, 2, 4, a, error));
    CHECK(error == "encodePng: empty image");
    CHECK_FALSE(fas::encodePng(kRgba.data(), 3, 2, 2, a, error));
    CHECK(error == "encodePng: 2 channels (expected 3 or 4)");
    CHECK(a.empty());
  }
}

TEST_CASE("writePng and readImage") {
  const fas::test::ScratchDir scratch("fas_test_image");
  const std::string& dir = scratch.path();
  fas::Image image;
  std::string error;

  SECTION("a written PNG reads back pixel for pixel") {
    const std::string path = dir + "/a.png";
    REQUIRE(fas::writePng(path, kRgba.data(), 3, 2, 4, error));
    REQUIRE(fas::readImage(path, image, error));
    CHECK(image.width == 3);
    CHECK(image.rgba == kRgba);
  }
  SECTION("a failed write names the file and leaves nothing") {
    const std::string path = dir + "/no/such/dir/a.png";
    REQUIRE_FALSE(fas::writePng(path, kRgba.data(), 3, 2, 4, error));
    CHECK_THAT(error, StartsWith(path + ": cannot write output"));
  }
  SECTION("an Image whose buffer does not match its size is refused") {
    fas::Image bad;
    bad.width = 4;
    bad.height = 4;
    bad.rgba.resize(12);
    REQUIRE_FALSE(fas::writePng(dir + "/bad.png", bad, error));
    CHECK(error == dir + "/bad.png: image buffer holds 12 bytes, not 4 x 4 x 4");
  }
  SECTION("a missing file is an error naming it") {
    REQUIRE_FALSE(fas::readImage(dir + "/none.png", image, error));
    CHECK_THAT(error, StartsWith(dir + "/none.png: cannot open file"));
  }
}

// Round trips of the OpenEXR writer/reader and the PNG encoder, plus hostile input.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <stb_image.h>

#include "common/scratch_dir.h"
#include "fas/formats/exr.h"
#include "fas/formats/io.h"
#include "fas/formats/image.h"

namespace {

fas::ExrImage makeRenderLike(uint32_t w, uint32_t h) {
  fas::ExrImage img;
  img.width = w;
  img.height = h;
  for (const char* name : {"R", "G", "B", "Z", "N.X", "N.Y", "N.Z"}) img.channels.push_back({name, {}});
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const float fx = float(x) / float(w), fy = float(y) / float(h);
      img.channels[0].data.push_back(fx);
      img.channels[1].data.push_back(fy);
      img.channels[2].data.push_back(fx * fy * 3.5f);  // above 1: linear HDR values survive
      img.channels[3].data.push_back((x + y) % 7 == 0 ? std::numeric_limits<float>::infinity() : 10.f + fx);
      img.channels[4].data.push_back(0.f);
      img.channels[5].data.push_back(-0.6f);
      img.channels[6].data.push_back(0.8f);
    }
  return img;
}

}  // namespace

TEST_CASE("encodeExr and decodeExr", "[exr]") {
  SECTION("the channels written are read back bit for bit") {
    const fas::ExrImage img = makeRenderLike(37, 21);
    std::vector<uint8_t> bytes;
    std::string error;
    REQUIRE(fas::encodeExr(bytes, img, "mem.exr", error));
    fas::ExrImage back;
    REQUIRE(fas::decodeExr(back, bytes, "mem.exr", error));
    CHECK(back.width == 37);
    CHECK(back.height == 21);
    REQUIRE(back.channels.size() == 7);
    for (const fas::ExrChannel& c : img.channels) {
      const fas::ExrChannel* b = back.find(c.name);
      REQUIRE(b != nullptr);
      CHECK(b->data == c.data);
    }
  }

  SECTION("a file written to disk reads back") {
    const fas::ExrImage img = makeRenderLike(8, 8);
    const fas::test::ScratchDir dir("fas_test_exr");
    const std::string path = dir.file("roundtrip.exr");
    std::string error;
    REQUIRE(fas::writeExr(path, img, error));
    fas::ExrImage back;
    REQUIRE(fas::readExr(back, path, error));
    CHECK(back.find("Z")->data == img.find("Z")->data);
  }

  SECTION("a channel of the wrong size is refused with a message") {
    fas::ExrImage img = makeRenderLike(4, 4);
    img.channels[2].data.pop_back();
    std::vector<uint8_t> bytes;
    std::string error;
    CHECK_FALSE(fas::encodeExr(bytes, img, "bad.exr", error));
    CHECK(error.rfind("bad.exr: ", 0) == 0);
    CHECK(bytes.empty());
  }

  SECTION("truncated and garbage input fail with a message and no exception") {
    const fas::ExrImage img = makeRenderLike(16, 16);
    std::vector<uint8_t> bytes;
    std::string error;
    REQUIRE(fas::encodeExr(bytes, img, "t.exr", error));
    for (size_t cut : {size_t(0), size_t(3), size_t(40), bytes.size() / 2, bytes.size() - 1}) {
      std::vector<uint8_t> part(bytes.begin(), bytes.begin() + long(cut));
      fas::ExrImage back;
      error.clear();
      CHECK_FALSE(fas::decodeExr(back, part, "t.exr", error));
      CHECK(error.rfind("t.exr: ", 0) == 0);
    }
    std::vector<uint8_t> garbage(bytes.size(), 0x5a);
    fas::ExrImage back;
    CHECK_FALSE(fas::decodeExr(back, garbage, "g.exr", error));
  }
}

TEST_CASE("encodePng", "[png]") {
  SECTION("pixels decode back unchanged and the bytes are deterministic") {
    fas::Image img;
    img.width = 19;
    img.height = 7;
    for (uint32_t i = 0; i < img.width * img.height; ++i)
      img.rgba.insert(img.rgba.end(), {uint8_t(i), uint8_t(3 * i), uint8_t(255 - i), 255});
    std::vector<uint8_t> a, b;
    std::string error;
    REQUIRE(fas::encodePng(img.rgba.data(), img.width, img.height, 4, a, error));
    REQUIRE(fas::encodePng(img.rgba.data(), img.width, img.height, 4, b, error));
    CHECK(a == b);
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load_from_memory(a.data(), int(a.size()), &w, &h, &n, 4);
    REQUIRE(px != nullptr);
    CHECK(w == 19);
    CHECK(h == 7);
    CHECK(std::vector<uint8_t>(px, px + 19 * 7 * 4) == img.rgba);
    stbi_image_free(px);
  }

  SECTION("a bad size is refused") {
    const uint8_t pixels[4] = {1, 2, 3, 4};
    std::vector<uint8_t> out;
    std::string error;
    CHECK_FALSE(fas::encodePng(pixels, 0, 1, 4, out, error));
    CHECK_FALSE(fas::encodePng(pixels, 1, 1, 2, out, error));
    CHECK(error.find("channels") != std::string::npos);
  }
}

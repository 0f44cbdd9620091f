#pragma once
// OpenEXR images of float channels (preview renders for tools: linear color, depth, normals).
// All OpenEXR exceptions are caught inside and come back as one line "<path>: <problem>".
//
// Channels are 32-bit float, scanline, ZIP-compressed. OpenEXR stores channels sorted by
// name; the reader returns them in that order. Names used by fas-eval: R, G, B (linear RGB),
// Z (view depth, +inf where uncovered), N.X, N.Y, N.Z (world-space normal).

#include <cstdint>
#include <string>
#include <vector>

namespace fas {

struct ExrChannel {
  std::string name;
  std::vector<float> data;  // width * height, rows top to bottom
};

struct ExrImage {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<ExrChannel> channels;
  // The channel called `name`, or nullptr.
  const ExrChannel* find(const std::string& name) const;
};

// Encodes to bytes in memory. `name` is only used in the error message.
bool encodeExr(std::vector<uint8_t>& out, const ExrImage& image, const std::string& name, std::string& error);
// Encodes and writes atomically (no partial file on failure).
bool writeExr(const std::string& path, const ExrImage& image, std::string& error);

// Decodes every channel as float (half and uint channels are converted).
bool decodeExr(ExrImage& out, const std::vector<uint8_t>& bytes, const std::string& name, std::string& error);
bool readExr(ExrImage& out, const std::string& path, std::string& error);

}  // namespace fas

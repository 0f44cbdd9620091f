// OpenEXR 3.1 reading and writing through in-memory streams, so that writes go through
// writeFileAtomic (no partial files) and every exception stays inside this file.

#include "fas/formats/exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <algorithm>
#include <cstring>
#include <exception>

#include "fas/formats/io.h"

namespace fas {
namespace {

class MemoryOStream : public Imf::OStream {
 public:
  explicit MemoryOStream(std::vector<uint8_t>& out) : Imf::OStream("memory"), out_(out) {}
  void write(const char c[], int n) override {
    if (pos_ + size_t(n) > out_.size()) out_.resize(pos_ + size_t(n));
    std::memcpy(out_.data() + pos_, c, size_t(n));
    pos_ += size_t(n);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = size_t(pos); }

 private:
  std::vector<uint8_t>& out_;
  size_t pos_ = 0;
};

class MemoryIStream : public Imf::IStream {
 public:
  explicit MemoryIStream(const std::vector<uint8_t>& bytes) : Imf::IStream("memory"), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || pos_ + size_t(n) > bytes_.size()) throw std::runtime_error("unexpected end of file");
    std::memcpy(c, bytes_.data() + pos_, size_t(n));
    pos_ += size_t(n);
    return pos_ < bytes_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = size_t(std::min<uint64_t>(pos, bytes_.size())); }

 private:
  const std::vector<uint8_t>& bytes_;
  size_t pos_ = 0;
};

}  // namespace

const ExrChannel* ExrImage::find(const std::string& name) const {
  for (const ExrChannel& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

bool encodeExr(std::vector<uint8_t>& out, const ExrImage& image, const std::string& name, std::string& error) {
  out.clear();
  const size_t pixels = size_t(image.width) * image.height;
  if (image.width == 0 || image.height == 0 || image.width > (1u << 30) / image.height) {
    error = name + ": cannot encode EXR: bad image size";
    return false;
  }
  if (image.channels.empty()) {
    error = name + ": cannot encode EXR: no channels";
    return false;
  }
  for (const ExrChannel& c : image.channels)
    if (c.data.size() != pixels || c.name.empty()) {
      error = name + ": cannot encode EXR: channel '" + c.name + "' has " + std::to_string(c.data.size()) +
              " values for " + std::to_string(pixels) + " pixels";
      return false;
    }
  try {
    Imf::Header header(int(image.width), int(image.height));
    header.compression() = Imf::ZIP_COMPRESSION;
    Imf::FrameBuffer fb;
    for (const ExrChannel& c : image.channels) {
      header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
      fb.insert(c.name, Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(c.data.data())),
                                   sizeof(float), sizeof(float) * image.width));
    }
    MemoryOStream stream(out);
    Imf::OutputFile file(stream, header, 1);
    file.setFrameBuffer(fb);
    file.writePixels(int(image.height));
  } catch (const std::exception& e) {
    out.clear();
    error = name + ": cannot encode EXR: " + e.what();
    return false;
  }
  return true;
}

bool writeExr(const std::string& path, const ExrImage& image, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!encodeExr(bytes, image, path, error)) return false;
  return writeFileAtomic(path, bytes.data(), bytes.size(), error);
}

bool decodeExr(ExrImage& out, const std::vector<uint8_t>& bytes, const std::string& name, std::string& error) {
  out = ExrImage{};
  try {
    MemoryIStream stream(bytes);
    Imf::InputFile file(stream, 1);
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || h <= 0 || w * h > (int64_t(1) << 28)) {
      error = name + ": EXR data window " + std::to_string(w) + "x" + std::to_string(h) + " is empty or too large";
      return false;
    }
    out.width = uint32_t(w);
    out.height = uint32_t(h);
    Imf::FrameBuffer fb;
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      if (it.channel().xSampling != 1 || it.channel().ySampling != 1) {
        error = name + ": EXR channel '" + it.name() + "' is subsampled (not supported)";
        out = ExrImage{};
        return false;
      }
      out.channels.push_back({it.name(), std::vector<float>(size_t(w * h), 0.f)});
    }
    for (ExrChannel& c : out.channels) {
      // The slice base is offset so that pixel (dw.min.x, dw.min.y) lands on data[0].
      char* base = reinterpret_cast<char*>(c.data.data()) -
                   (int64_t(dw.min.x) + int64_t(dw.min.y) * w) * int64_t(sizeof(float));
      fb.insert(c.name, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(w)));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
  } catch (const std::exception& e) {
    out = ExrImage{};
    error = name + ": cannot read EXR: " + e.what();
    return false;
  }
  return true;
}

bool readExr(ExrImage& out, const std::string& path, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!readFileBytes(path, bytes, error)) return false;
  return decodeExr(out, bytes, path, error);
}

}  // namespace fas

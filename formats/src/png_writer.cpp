// PNG encoding with stb_image_write (the implementation is compiled into libstb).

#include "fas/formats/png_writer.h"

#include <stb_image_write.h>

#include "fas/formats/io.h"

namespace fas {
namespace {

void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  const auto* bytes = static_cast<const uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

}  // namespace

bool encodeRgbaPng(std::vector<uint8_t>& out, const Image& image, const std::string& name, std::string& error) {
  out.clear();
  if (image.width == 0 || image.height == 0 || image.width > 65535 || image.height > 65535 ||
      image.rgba.size() != size_t(image.width) * image.height * 4) {
    error = name + ": cannot encode PNG: bad image size " + std::to_string(image.width) + "x" +
            std::to_string(image.height);
    return false;
  }
  if (!stbi_write_png_to_func(appendBytes, &out, int(image.width), int(image.height), 4, image.rgba.data(),
                              int(image.width) * 4)) {
    error = name + ": PNG encoder failed";
    out.clear();
    return false;
  }
  return true;
}

bool writeRgbaPng(const std::string& path, const Image& image, std::string& error) {
  std::vector<uint8_t> bytes;
  if (!encodeRgbaPng(bytes, image, path, error)) return false;
  return writeFileAtomic(path, bytes.data(), bytes.size(), error);
}

}  // namespace fas

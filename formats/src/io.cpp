#include "fas/formats/io.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace fas {

bool readFileBytes(const std::string& path, std::vector<uint8_t>& out, std::string& error) {
  out.clear();
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    error = path + ": cannot open file (" + std::strerror(errno) + ")";
    return false;
  }
  if (S_ISDIR(st.st_mode)) {
    error = path + ": is a directory, not a file";
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    error = path + ": is not a regular file";
    return false;
  }
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    error = path + ": cannot open file (" + std::strerror(errno) + ")";
    return false;
  }
  out.resize(size_t(st.st_size));
  const size_t got = out.empty() ? 0 : std::fread(out.data(), 1, out.size(), f);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed || got != out.size()) {
    error = path + ": read error";
    out.clear();
    return false;
  }
  return true;
}

bool readModelFileBytes(const std::string& path, std::vector<uint8_t>& out, std::string& error) {
  if (!readFileBytes(path, out, error)) return false;
  if (out.empty()) {
    error = path + ": file is empty (0 bytes)";
    return false;
  }
  return true;
}

static std::string temporaryName(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  return path + ".tmp." + std::to_string(getpid()) + "." + std::to_string(counter++);
}

bool writeFilesAtomic(const std::vector<OutputFile>& files, std::string& error) {
  std::vector<std::string> temps;
  auto cleanup = [&] {
    for (const std::string& t : temps) std::remove(t.c_str());
  };
  for (const OutputFile& file : files) {
    const std::string temp = temporaryName(file.path);
    FILE* f = std::fopen(temp.c_str(), "wb");
    if (!f) {
      error = file.path + ": cannot write output (" + std::strerror(errno) + ")";
      cleanup();
      return false;
    }
    temps.push_back(temp);
    size_t put = (file.bytes.empty() ? 0 : std::fwrite(file.bytes.data(), 1, file.bytes.size(), f)) +
                 (file.tail.empty() ? 0 : std::fwrite(file.tail.data(), 1, file.tail.size(), f));
    bool streamed = true;
    if (file.stream) {
      try {
        streamed = file.stream([&](const void* data, size_t size) {
          const size_t n = size ? std::fwrite(data, 1, size, f) : 0;
          put += n;
          return n == size;
        });
      } catch (...) {  // out of memory while producing it: no temporary file stays behind
        std::fclose(f);
        cleanup();
        throw;
      }
    }
    const bool io_ok = std::ferror(f) == 0 && std::fflush(f) == 0;
    const int io_errno = errno;  // of the failed write or flush
    const bool closed = std::fclose(f) == 0;
    if (!io_ok || !closed) {
      error = file.path + ": write failed (" + std::strerror(!io_ok ? io_errno : errno) + ")";
      cleanup();
      return false;
    }
    // A stream that fails or produces other than the bytes announced (the sizes are in the
    // file's own header: a GLB's lengths, a .gltf's byteLength) is the writer's fault.
    if (!streamed || put != file.size()) {
      error = file.path + ": write failed (" +
              (streamed ? std::to_string(put) + " bytes produced, " + std::to_string(file.size()) + " announced"
                        : std::string("its data could not be produced")) +
              ")";
      cleanup();
      return false;
    }
  }
  // Rename in order: a .gltf is listed after its .bin, so the file that references the other
  // appears last.
  for (size_t i = 0; i < files.size(); ++i) {
    if (std::rename(temps[i].c_str(), files[i].path.c_str()) != 0) {
      error = files[i].path + ": cannot rename output into place (" + std::strerror(errno) + ")";
      for (size_t j = i; j < temps.size(); ++j) std::remove(temps[j].c_str());
      return false;
    }
  }
  return true;
}

bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string& error) {
  OutputFile file;
  file.path = path;
  file.bytes.assign(static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
  return writeFilesAtomic({file}, error);
}

std::string printableText(const std::string& text) {
  constexpr size_t kMaxChars = 80;
  std::string out = text.size() > kMaxChars ? text.substr(0, kMaxChars) : text;
  for (char& c : out)
    if (c < 0x20 || c > 0x7e) c = '?';
  if (text.size() > kMaxChars) out += "...";
  return out;
}

std::string fileExtension(const std::string& path) {
  const size_t slash = path.find_last_of("/\\");
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace fas

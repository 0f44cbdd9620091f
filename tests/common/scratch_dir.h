#pragma once
// A test's scratch folder. It lives on the stack so that the folder and everything in it go
// when the test case or section ends, also when an assertion fails (Catch2 unwinds by throwing).

#include <stdlib.h>  // mkdtemp (POSIX)

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace fas::test {

class ScratchDir {
 public:
  // A new folder "<temp>/<prefix>_XXXXXX"; <temp> follows TMPDIR. Throws (the test fails with
  // the message) when it cannot be made.
  explicit ScratchDir(const std::string& prefix) {
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) throw std::runtime_error("ScratchDir: no temporary directory: " + ec.message());
    std::string tmpl = (base / (prefix + "_XXXXXX")).string();
    if (mkdtemp(tmpl.data()) == nullptr) {
      const int err = errno;
      throw std::runtime_error("ScratchDir: cannot create " + tmpl + ": " + std::strerror(err));
    }
    path_ = tmpl;
  }

  // One owner: a copy would remove the folder under the other.
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  // error_code overload: a destructor must not throw, and a failed cleanup must not fail a test.
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace fas::test

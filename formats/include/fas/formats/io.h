#pragma once
// File helpers shared by every reader and writer in formats/. Errors come back as one line,
// "<path>: <problem>", never as exceptions.

#include <cstdint>
#include <string>
#include <vector>

namespace fas {

// Reads a whole regular file. Fails with a message for a missing file, a directory, or an
// unreadable one. An empty file is read as zero bytes (the caller decides if that is an error).
bool readFileBytes(const std::string& path, std::vector<uint8_t>& out, std::string& error);

// One file of a multi-file output (a .gltf and its .bin).
struct OutputFile {
  std::string path;
  std::vector<uint8_t> bytes;
  // Written after `bytes`: a large buffer (a GLB's BIN chunk) follows its header without
  // being copied behind it first.
  std::vector<uint8_t> tail = {};
  size_t size() const { return bytes.size() + tail.size(); }
};

// Writes every file to a temporary name beside its target, then renames them all into place,
// so a failed or interrupted write leaves no partial output. On failure every temporary file is
// removed and no target is touched.
bool writeFilesAtomic(const std::vector<OutputFile>& files, std::string& error);
bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string& error);

// Lower-case extension with the dot (".ply"), or "" when there is none.
std::string fileExtension(const std::string& path);

}  // namespace fas

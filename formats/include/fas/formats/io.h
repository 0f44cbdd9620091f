#pragma once
// File helpers shared by every reader and writer in formats/. Errors come back as one line,
// "<path>: <problem>", never as exceptions.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace fas {

// Reads a whole regular file. Fails with a message for a missing file, a directory, or an
// unreadable one. An empty file is read as zero bytes (the caller decides if that is an error).
bool readFileBytes(const std::string& path, std::vector<uint8_t>& out, std::string& error);
// readFileBytes for a model file, where an empty file is an error: "<path>: file is empty (0 bytes)".
bool readModelFileBytes(const std::string& path, std::vector<uint8_t>& out, std::string& error);

// Where a streamed part of an output file goes: writes `size` bytes, false when that failed.
using ByteWriter = std::function<bool(const void* data, size_t size)>;

// One file of a multi-file output (a .gltf and its .bin).
struct OutputFile {
  std::string path;
  std::vector<uint8_t> bytes;
  // Written after `bytes`: a large buffer (a GLB's BIN chunk) follows its header without
  // being copied behind it first.
  std::vector<uint8_t> tail = {};
  // Written after `tail`, when set: `stream_size` bytes that `stream` produces while the file
  // is written, in as many calls of the writer as it likes (false: it failed or the writer
  // did), so that a large buffer never exists whole in memory. What it reads must outlive
  // the write.
  std::function<bool(const ByteWriter& write)> stream = {};
  size_t stream_size = 0;
  size_t size() const { return bytes.size() + tail.size() + stream_size; }
};

// Writes every file to a temporary name beside its target, then renames them all into place,
// so a failed or interrupted write leaves no partial output. On failure every temporary file is
// removed and no target is touched.
bool writeFilesAtomic(const std::vector<OutputFile>& files, std::string& error);
bool writeFileAtomic(const std::string& path, const void* data, size_t size, std::string& error);

// Lower-case extension with the dot (".ply"), or "" when there is none.
std::string fileExtension(const std::string& path);

// A string read from a file, fit for a one-line error message: bytes outside printable ASCII
// become '?', and past 80 characters it is cut off with "...".
std::string printableText(const std::string& text);

}  // namespace fas

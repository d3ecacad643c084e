// Whole-file reads and atomic writes (temporary name + rename: a crash never leaves a half
// file that looks complete).
#pragma once
#include <string>

namespace mhbs {

/// Write `content` to `path` atomically; throws Error naming the file.
void write_file_atomic(const std::string& path, const std::string& content);
/// The whole file as bytes; throws Error naming the file when it cannot be read.
std::string read_file(const std::string& path);

}  // namespace mhbs

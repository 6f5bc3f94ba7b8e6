#pragma once
/// @file
/// Output files: the one home of writing the library's result files.

#include <string>

namespace formpursuit {

/// Writes `text` to `path` through a temporary file in the same directory and a rename,
/// so that a failed run never leaves a half-written file.
/// @throws std::runtime_error if the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace formpursuit

#pragma once
/// @file
/// Output files: the one home of writing the library's result files, either whole (atomically)
/// or row by row (appended and flushed, for runs that must survive an interruption).

#include <cstdio>
#include <string>
#include <string_view>

namespace formpursuit {

/// Writes `text` to `path` through a temporary file in the same directory and a rename,
/// so that a failed run never leaves a half-written file.
/// @throws std::runtime_error if the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& text);

/// A file that text is appended to and flushed after every append, so that an interruption
/// (or a crash) loses no finished row: the file is always the text appended so far, except
/// possibly a partial last append after a crash.
class AppendedFile {
 public:
  enum class Mode {
    truncate,  ///< start an empty file (created if missing)
    append     ///< keep what the file holds and add to its end (created if missing)
  };
  /// @throws std::runtime_error "cannot write PATH: reason" if the file cannot be opened.
  AppendedFile(std::string path, Mode mode);
  ~AppendedFile();
  AppendedFile(AppendedFile&& other) noexcept;
  AppendedFile& operator=(AppendedFile&& other) noexcept;
  AppendedFile(const AppendedFile&) = delete;
  AppendedFile& operator=(const AppendedFile&) = delete;

  /// Appends `text` and flushes it to the operating system.
  /// @throws std::runtime_error "cannot write PATH: reason" on a short write or a failed flush.
  void append(std::string_view text);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::FILE* file_{nullptr};
};

}  // namespace formpursuit

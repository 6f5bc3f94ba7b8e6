#pragma once
/// @file
/// Output files: the one home of writing the library's result files, either whole (atomically)
/// or row by row (appended and flushed, for runs that must survive an interruption), and of
/// checked writes to standard output. The file rules are docs/interface.md "Output files".

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace formpursuit {

/// Writes `text` to `path`, every write checked:
/// - "-": standard output (flushed);
/// - an absent path or a regular file: a temporary file in the same directory, written,
///   flushed and fsynced, then renamed over `path` (the old file stays until the new one is
///   complete, so a failed run never leaves a half-written file);
/// - a symbolic link: its target, by the same rules (the link stays a link);
/// - anything else (a character device such as /dev/null, a FIFO, /proc/self/fd/N): written
///   into directly, never renamed over.
/// @throws std::runtime_error "cannot write PATH: reason" if any step fails.
void write_file_atomically(const std::string& path, const std::string& text);

/// Writes `text` to standard output and flushes it.
/// @throws std::runtime_error "cannot write standard output: reason" if either fails
///         (e.g. `> /dev/full`).
void write_standard_output(std::string_view text);

/// Gives standard output, when it is not a terminal, a 1 MiB buffer: a command's output then
/// reaches the system in the final check_standard_output (where a failure's reason, e.g.
/// "No space left on device", is still known) unless it is longer. Call before any output.
void buffer_standard_output();

/// Flushes standard output (std::cout and stdout) and checks that no write to it failed.
/// @throws std::runtime_error "cannot write standard output: reason" otherwise.
void check_standard_output();

/// A result file written in pieces and made visible whole, by the rules of
/// write_file_atomically: a regular or absent file gets a temporary file in the same
/// directory, fsynced and renamed over it by commit(); a device, a FIFO or an open descriptor
/// (/dev/stdout, /proc/self/fd/N) is written into directly; "-" is standard output. Without
/// commit() (an error, an interrupted run) the temporary file is removed and the old file stays.
class AtomicFile {
 public:
  /// @throws std::runtime_error "cannot write PATH: reason" if it cannot be opened.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// @throws std::runtime_error "cannot write PATH: reason" on a failed or short write.
  void write(std::string_view text);
  /// Makes the file visible (rename) after an fsync.
  /// @throws std::runtime_error "cannot write PATH: reason" if that fails (the old file stays).
  void commit();
  const std::string& path() const { return path_; }

 private:
  enum class Kind { standard_output, descriptor, in_place, replacing };
  std::string path_;
  Kind kind_{Kind::replacing};
  int fd_{-1};
  std::string target_, temp_;
  bool committed_{false};
};


/// A file that text is appended to and flushed after every append, so that an interruption
/// (or a crash) loses no finished row: the file is always the text appended so far, except
/// possibly a partial last append after a crash. A regular file is held under an exclusive
/// lock (flock) while the object lives, so that two runs never interleave their rows; the lock
/// belongs to the open file, so a second AppendedFile on the same file conflicts even in one
/// process.
class AppendedFile {
 public:
  enum class Mode {
    truncate,  ///< start an empty file (created if missing)
    append     ///< keep what the file holds and add to its end (created if missing)
  };
  /// Opens (and locks) the file; truncate mode empties it only once the lock is held.
  /// @throws std::runtime_error "cannot write PATH: reason" if the file cannot be opened;
  ///         "PATH is in use by another run" if another open file holds its lock.
  AppendedFile(std::string path, Mode mode);
  ~AppendedFile();
  AppendedFile(AppendedFile&& other) noexcept;
  AppendedFile& operator=(AppendedFile&& other) noexcept;
  AppendedFile(const AppendedFile&) = delete;
  AppendedFile& operator=(const AppendedFile&) = delete;

  /// Appends `text` and hands it to the operating system.
  /// @throws std::runtime_error "cannot write PATH: reason" on a failed or short write.
  void append(std::string_view text);
  /// Cuts a regular file to `size` bytes (appends then continue there); no-op otherwise.
  /// @throws std::runtime_error "cannot write PATH: reason" if it fails.
  void truncate(unsigned long long size);
  const std::string& path() const { return path_; }
  /// A regular file (locked, cut by truncate); false for a device or a FIFO.
  bool regular() const { return regular_; }

 private:
  std::string path_;
  int fd_{-1};
  bool regular_{false};
};


/// An anonymous scratch file for data too large to keep in memory (the Monte-Carlo margins
/// behind exact quantiles): created in $TMPDIR (else /tmp) and unlinked at once (O_TMPFILE,
/// or mkstemp then unlink where the file system lacks it), so that it has no name, nobody
/// else can open it, and the system reclaims it when the descriptor closes, even after a
/// crash or a kill. Bytes are appended and read back by offset. Not thread-safe.
class ScratchFile {
 public:
  /// @throws std::runtime_error "cannot create a temporary file in DIR: reason".
  ScratchFile();
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  /// Appends `bytes` bytes of `data`.
  /// @throws std::runtime_error "cannot write a temporary file in DIR: reason" on a failed
  ///         or short write (e.g. a full file system).
  void append(const void* data, std::size_t bytes);
  /// Reads up to `bytes` bytes at `offset` into `data`; returns the bytes read (fewer only at
  /// the end of the file).
  /// @throws std::runtime_error "cannot read a temporary file in DIR: reason".
  std::size_t read(std::uint64_t offset, void* data, std::size_t bytes) const;
  /// The bytes appended so far.
  std::uint64_t size() const { return size_; }
  /// The directory it lives in (for messages).
  const std::string& directory() const { return directory_; }

 private:
  std::string directory_;
  int fd_{-1};
  std::uint64_t size_{0};
};

}  // namespace formpursuit

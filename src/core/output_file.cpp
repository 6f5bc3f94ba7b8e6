#include "formpursuit/core/output_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <utility>

namespace formpursuit {
namespace {

[[noreturn]] void fail_write(const std::string& path, int err) {
  throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
}

/// Writes all of `text` to `fd`, retrying short writes and EINTR; returns 0 or the errno.
int write_all(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    if (n == 0) return EIO;
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

/// The descriptor N named by "/proc/self/fd/N" or "/dev/fd/N" (what /dev/stdout leads to), or -1.
int named_descriptor(const std::filesystem::path& p) {
  const std::string s = p.string();
  for (const std::string_view prefix : {std::string_view("/proc/self/fd/"), std::string_view("/dev/fd/")}) {
    if (!s.starts_with(prefix) || s.size() == prefix.size() || s.size() > prefix.size() + 9) continue;
    const std::string digits = s.substr(prefix.size());
    if (digits.find_first_not_of("0123456789") == std::string::npos) return std::stoi(digits);
  }
  return -1;
}

/// `path` with every symbolic link along the last component followed (the link itself is
/// kept, its target written), so that a link to a regular file is replaced at the target and
/// a link to a device is written into.
std::filesystem::path resolve_links(const std::filesystem::path& path) {
  std::filesystem::path p = path;
  for (int hops = 0; hops < 40; ++hops) {  // 40: the kernel's own limit on a chain of links
    // An open descriptor is written into, whatever it leads to: following its magic link to
    // a regular file would replace the file behind the descriptor instead of writing to it.
    if (named_descriptor(p) >= 0) return p;
    std::error_code ec;
    if (!std::filesystem::is_symlink(std::filesystem::symlink_status(p, ec))) return p;
    const std::filesystem::path target = std::filesystem::read_symlink(p, ec);
    if (ec) return p;
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
  return p;
}

/// The mode a new file gets from open(2) with 0666: mkstemp's 0600 would hide results from
/// other users, unlike every earlier release.
mode_t default_file_mode() {
  const mode_t mask = ::umask(0);
  ::umask(mask);
  return 0666 & ~mask;
}

/// The reason of the first failed write to standard output that was seen as it happened.
int first_stdout_error = 0;

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_ == "-") {
    kind_ = Kind::standard_output;
    return;
  }
  const std::filesystem::path target = resolve_links(path_);
  if (const int fd = named_descriptor(target); fd >= 0) {
    kind_ = Kind::descriptor;
    fd_ = fd;  // not ours to close
    if (fd == STDOUT_FILENO) check_standard_output();  // stdio's buffer first, to keep the order
    return;
  }
  struct stat st {};
  if (::stat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    kind_ = Kind::in_place;  // a device or a FIFO: written into, never renamed over
    fd_ = ::open(target.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) fail_write(path_, errno);
    return;
  }
  kind_ = Kind::replacing;
  target_ = target.string();
  temp_ = target_ + ".tmp-XXXXXX";
  fd_ = ::mkstemp(temp_.data());
  if (fd_ < 0) fail_write(path_, errno);
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (kind_ == Kind::in_place || kind_ == Kind::replacing) ::close(fd_);
  if (kind_ == Kind::replacing) ::unlink(temp_.c_str());
}

void AtomicFile::write(std::string_view text) {
  if (kind_ == Kind::standard_output) return write_standard_output(text);
  if (const int err = write_all(fd_, text)) fail_write(path_, err);
}

void AtomicFile::commit() {
  int err = 0;
  if (kind_ == Kind::replacing) {
    if (::fchmod(fd_, default_file_mode()) != 0) err = errno;
    if (!err && ::fsync(fd_) != 0) err = errno;  // the rename must not expose unwritten data
  }
  if ((kind_ == Kind::in_place || kind_ == Kind::replacing) && ::close(fd_) != 0 && !err && errno != EINTR) err = errno;
  if (kind_ == Kind::in_place || kind_ == Kind::replacing) fd_ = -1;
  if (!err && kind_ == Kind::replacing && std::rename(temp_.c_str(), target_.c_str()) != 0) err = errno;
  if (kind_ == Kind::standard_output) check_standard_output();
  committed_ = true;
  if (err) {
    if (kind_ == Kind::replacing) ::unlink(temp_.c_str());
    fail_write(path_, err);
  }
}

void write_file_atomically(const std::string& path, const std::string& text) {
  AtomicFile file(path);
  file.write(text);
  file.commit();
}

void buffer_standard_output() {
  static char buffer[1 << 20];
  if (!::isatty(STDOUT_FILENO)) std::setvbuf(stdout, buffer, _IOFBF, sizeof buffer);
}

void write_standard_output(std::string_view text) {
  errno = 0;
  std::cout.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!std::cout && !first_stdout_error) first_stdout_error = errno;
  check_standard_output();
}

void check_standard_output() {
  errno = 0;
  std::cout.flush();
  const bool stream_ok = static_cast<bool>(std::cout);
  const bool stdio_ok = std::fflush(stdout) == 0 && !std::ferror(stdout);
  if (stream_ok && stdio_ok) return;
  const int err = errno ? errno : first_stdout_error;
  std::cout.clear();  // report once: the exit path flushes again
  std::clearerr(stdout);
  throw std::runtime_error(std::string("cannot write standard output: ") +
                           (err ? std::strerror(err) : "write failed"));
}

AppendedFile::AppendedFile(std::string path, Mode mode) : path_(std::move(path)) {
  // No O_TRUNC: a file another run holds must not be emptied before its lock is tested.
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
  if (fd_ < 0) fail_write(path_, errno);
  struct stat st {};
  regular_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  // Only regular files are locked: two runs may well both write to /dev/null.
  if (regular_ && ::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK) throw std::runtime_error(path_ + " is in use by another run");
    fail_write(path_, err);
  }
  if (mode == Mode::truncate) {
    try {
      truncate(0);
    } catch (...) {
      ::close(fd_);
      fd_ = -1;
      throw;
    }
  }
}

AppendedFile::~AppendedFile() {
  if (fd_ >= 0) ::close(fd_);
}

AppendedFile::AppendedFile(AppendedFile&& other) noexcept
    : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)), regular_(other.regular_) {}

AppendedFile& AppendedFile::operator=(AppendedFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = std::exchange(other.fd_, -1);
    regular_ = other.regular_;
  }
  return *this;
}

void AppendedFile::append(std::string_view text) {
  if (const int err = write_all(fd_, text)) fail_write(path_, err);
}

void AppendedFile::truncate(unsigned long long size) {
  if (regular_ && ::ftruncate(fd_, static_cast<off_t>(size)) != 0) fail_write(path_, errno);
}


// ---------------------------------------------------------------------------------------
// Scratch files

namespace {

std::string scratch_directory() {
  const char* dir = std::getenv("TMPDIR");
  return dir && *dir ? std::string(dir) : std::string("/tmp");
}

}  // namespace

ScratchFile::ScratchFile() : directory_(scratch_directory()) {
#ifdef O_TMPFILE
  fd_ = ::open(directory_.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
  if (fd_ < 0) {  // no O_TMPFILE here, or a file system without it: a named file, unlinked at once
    std::string name = directory_ + "/formpursuit-scratch-XXXXXX";
    fd_ = ::mkstemp(name.data());
    if (fd_ >= 0) ::unlink(name.c_str());
  }
  if (fd_ < 0) throw std::runtime_error("cannot create a temporary file in " + directory_ + ": " + std::strerror(errno));
  ::fcntl(fd_, F_SETFD, FD_CLOEXEC);
}

ScratchFile::~ScratchFile() {
  if (fd_ >= 0) ::close(fd_);
}

void ScratchFile::append(const void* data, std::size_t bytes) {
  const std::string_view text(static_cast<const char*>(data), bytes);
  if (const int err = write_all(fd_, text))
    throw std::runtime_error("cannot write a temporary file in " + directory_ + ": " + std::strerror(err));
  size_ += bytes;
}

std::size_t ScratchFile::read(std::uint64_t offset, void* data, std::size_t bytes) const {
  auto* out = static_cast<char*>(data);
  std::size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pread(fd_, out + done, bytes - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error("cannot read a temporary file in " + directory_ + ": " + std::strerror(errno));
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  return done;
}

}  // namespace formpursuit

#include "rheo/util/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <string>
#include <system_error>
#include <utility>

namespace rheo::util {
namespace {

[[noreturn]] void fail(int error, const std::filesystem::path& path, const char* what) {
  throw std::system_error(error, std::generic_category(), path.string() + ": " + what);
}

/// Closes FD when it goes out of scope (unless released).
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

void write_file_atomically(const std::filesystem::path& file, std::string_view text) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  {
    Fd fd(::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.get() < 0) fail(errno, temporary, "cannot open for writing");
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd.get(), text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(errno, temporary, "write failed");
      written += static_cast<std::size_t>(n);
    }
    if (::fsync(fd.get()) != 0) fail(errno, temporary, "fsync failed");
    if (::close(fd.release()) != 0) fail(errno, temporary, "close failed");
  }
  if (::rename(temporary.c_str(), file.c_str()) != 0) fail(errno, file, "cannot rename into place");
  // The rename is durable once the directory is on disk too.
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  Fd dir_fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dir_fd.get() >= 0 && ::fsync(dir_fd.get()) != 0 && errno != EINVAL) {
    fail(errno, dir, "fsync of the directory failed");
  }
}

void fsync_file(const std::filesystem::path& file) {
  {
    Fd fd(::open(file.c_str(), O_RDONLY | O_CLOEXEC));
    if (fd.get() < 0) fail(errno, file, "cannot open");
    if (::fsync(fd.get()) != 0) fail(errno, file, "fsync failed");
  }
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  Fd dir_fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dir_fd.get() >= 0 && ::fsync(dir_fd.get()) != 0 && errno != EINVAL) {
    fail(errno, dir, "fsync of the directory failed");
  }
}

bool update_derived_file(const std::filesystem::path& file, std::string_view text) {
  std::error_code ec;
  if (std::filesystem::file_size(file, ec) == text.size() && !ec) {
    std::ifstream in(file, std::ios::binary);
    std::string current(text.size(), '\0');
    if (in.read(current.data(), static_cast<std::streamsize>(current.size())) && current == text) {
      return false;
    }
  }
  const std::filesystem::path temporary = file.string() + ".tmp";
  {
    Fd fd(::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.get() < 0) fail(errno, temporary, "cannot open for writing");
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd.get(), text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(errno, temporary, "write failed");
      written += static_cast<std::size_t>(n);
    }
    if (::close(fd.release()) != 0) fail(errno, temporary, "close failed");
  }
  if (::rename(temporary.c_str(), file.c_str()) != 0) fail(errno, file, "cannot rename into place");
  return true;
}

}  // namespace rheo::util

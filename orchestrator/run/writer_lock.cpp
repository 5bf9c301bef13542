// WriterLock (rheo/runner.hpp): one `rheosweep run` per database, by file identity.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "rheo/runner.hpp"

namespace rheo {
namespace fs = std::filesystem;

namespace {

/// The pid recorded in lock file PATH, or "" if none can be read.
std::string lock_holder_pid(const fs::path& path) {
  std::ifstream in(path);
  std::string pid;
  if (!(in >> pid) || pid.find_first_not_of("0123456789") != std::string::npos) return "";
  return pid;
}

}  // namespace

WriterLock::WriterLock(const fs::path& db) {
  // 1. By identity: an open-file-description lock on one byte of the database file itself, far
  //    beyond the bytes SQLite locks (0x40000000 + 512). Every path that reaches the file (a
  //    symlink, a hard link, another relative spelling) meets the same lock. The file is
  //    created empty if absent (SQLite treats an empty file as a new database).
  db_fd_ = ::open(db.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (db_fd_ < 0) {
    throw RunError(db.string() + ": cannot open the database: " + std::strerror(errno));
  }
  struct flock range {};
  range.l_type = F_WRLCK;
  range.l_whence = SEEK_SET;
  range.l_start = kIdentityLockOffset;
  range.l_len = 1;
  if (::fcntl(db_fd_, F_OFD_SETLK, &range) != 0) {
    const int err = errno;
    ::close(db_fd_);
    db_fd_ = -1;
    if (err == EAGAIN || err == EACCES) {
      std::error_code ec;
      const fs::path real = fs::weakly_canonical(db, ec);
      const std::string holder = lock_holder_pid(fs::path((ec ? db : real).string() + ".lock"));
      throw RunError(db.string() + " is in use by another `rheosweep run`" +
                     (holder.empty() ? "" : " (pid " + holder + ")") +
                     (!ec && real != fs::absolute(db) ? " through " + real.string() : "") +
                     "; wait for it to finish or stop it first");
    }
    throw RunError(db.string() + ": cannot lock: " + std::strerror(err));
  }
  // 2. By name, on "<resolved DB>.lock": what earlier versions lock, and where the pid of the
  //    holder is written for the message above.
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(db, ec);
  const std::string path = (ec ? db : real).string() + ".lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RunError(path + ": cannot open the lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    ::close(db_fd_);
    db_fd_ = -1;
    if (err == EWOULDBLOCK) {
      std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
      throw RunError(db.string() + " is in use by another `rheosweep run`" +
                     (holder.empty() ? "" : " (pid " + holder + ")") +
                     "; wait for it to finish or stop it first");
    }
    throw RunError(path + ": cannot lock: " + std::strerror(err));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] ssize_t w = ::pwrite(fd_, pid.data(), pid.size(), 0);
  }
}

WriterLock::~WriterLock() {
  if (fd_ >= 0) ::close(fd_);        // releases the flock
  if (db_fd_ >= 0) ::close(db_fd_);  // releases the identity lock (the Store is closed by now)
}

}  // namespace rheo

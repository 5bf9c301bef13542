// WriterLock (rheo/runner.hpp): one `rheosweep run` per database, by file identity.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>

#include "rheo/runner.hpp"
#include "rheo/store.hpp"

namespace rheo {
namespace fs = std::filesystem;

namespace {

/// Room left in PATH_MAX for "DB.jobs/<16-character job id>/<file>", and in NAME_MAX for
/// "DB-journal".
constexpr std::size_t kMaxDatabasePath = PATH_MAX - 100;
constexpr std::size_t kMaxDatabaseName = NAME_MAX - 8;

/// The pid recorded in lock file PATH, or "" if none can be read.
std::string lock_holder_pid(const fs::path& path) {
  std::ifstream in(path);
  std::string pid;
  if (!(in >> pid) || pid.find_first_not_of("0123456789") != std::string::npos) return "";
  return pid;
}

/// Opens the lock file PATH (created 0644 if absent) for reading and writing, never through a
/// symbolic link (whose target would be truncated and overwritten with a pid) and only if it
/// is a regular file. Throws RunError naming PATH.
int open_lock_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
  if (fd < 0) {
    if (errno == ELOOP)
      throw RunError(path.string() +
                     ": is a symbolic link; expected the lock file rheosweep creates (remove the "
                     "link; its target is left as it is)");
    throw RunError(path.string() + ": cannot open the lock file: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw RunError(path.string() +
                   ": is not a regular file; expected the lock file rheosweep creates");
  }
  return fd;
}

}  // namespace

WriterLock::WriterLock(const fs::path& db) {
  // A path so long that DB.lock, DB-journal or the job directories' files beside it
  // (DB.jobs/<job id>/checkpoint.prev.json) would pass the system's limits: refused before
  // anything is created, not after the database file and its lock exist.
  const std::string absolute = fs::absolute(db).string();
  if (absolute.size() > kMaxDatabasePath)
    throw RunError(absolute.substr(0, 60) + "...: a database path of " +
                   std::to_string(absolute.size()) + " characters; expected at most " +
                   std::to_string(kMaxDatabasePath) +
                   " (the job directories beside it must stay below the system's " +
                   std::to_string(PATH_MAX) + ")");
  if (const auto name = db.filename().string(); name.size() > kMaxDatabaseName)
    throw RunError(db.string() + ": a database file name of " + std::to_string(name.size()) +
                   " characters; expected at most " + std::to_string(kMaxDatabaseName) +
                   " (SQLite adds -journal, rheosweep .jobs)");
  refuse_non_regular_database(db);  // a FIFO, a directory or a device is no database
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
  try {
    fd_ = open_lock_file(path);
  } catch (...) {
    ::close(db_fd_);
    db_fd_ = -1;
    throw;
  }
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

JobTreeLock::JobTreeLock(const fs::path& db) : db_(fs::absolute(db)) {}

JobTreeLock::~JobTreeLock() {
  for (const int fd : fds_) ::close(fd);
}

void JobTreeLock::hold(const fs::path& tree) {
  // Called for every job of a copied database: one look per distinct path.
  if (!examined_.insert(tree.string()).second) return;
  std::error_code ec;
  if (!fs::is_directory(tree, ec)) return;  // nothing there yet: nothing to share
  const fs::path path = tree / ".rheosweep-run.lock";
  const int fd = open_lock_file(path);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw RunError(path.string() + ": " + std::strerror(err));
  }
  const std::pair<unsigned long long, unsigned long long> identity{st.st_dev, st.st_ino};
  for (const auto& held : held_) {
    if (held == identity) {
      ::close(fd);
      return;
    }
  }
  struct flock range {};
  range.l_type = F_WRLCK;
  range.l_whence = SEEK_SET;
  range.l_start = 0;
  range.l_len = 1;
  if (::fcntl(fd, F_OFD_SETLK, &range) != 0) {
    const int err = errno;
    char buf[4096] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    ::close(fd);
    if (err != EAGAIN && err != EACCES)
      throw RunError(path.string() + ": cannot lock: " + std::strerror(err));
    // "pid N\ndatabase PATH\n", as written below.
    std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
    std::string pid, database;
    if (holder.rfind("pid ", 0) == 0) pid = holder.substr(4, holder.find('\n') - 4);
    if (const auto at = holder.find("\ndatabase "); at != std::string::npos) {
      database = holder.substr(at + 10);
      while (!database.empty() && database.back() == '\n') database.pop_back();
    }
    throw RunError(
        "job directory tree " + tree.string() + " is in use by another `rheosweep run`" +
        (pid.empty() ? ""
                     : " (pid " + pid + (database.empty() ? "" : ", database " + database) + ")") +
        "; two runs must not share job directories (a copy of a database still "
        "names the original's): wait for it to finish or stop it first");
  }
  const std::string owner =
      "pid " + std::to_string(::getpid()) + "\ndatabase " + db_.string() + "\n";
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] ssize_t w = ::pwrite(fd, owner.data(), owner.size(), 0);
  }
  fds_.push_back(fd);
  held_.push_back(identity);
}

}  // namespace rheo

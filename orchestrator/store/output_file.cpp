#include "rheo/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <optional>
#include <vector>

namespace rheo {
namespace fs = std::filesystem;

namespace {

struct Identity {
  dev_t dev = 0;
  ino_t ino = 0;
  bool operator==(const Identity& o) const { return dev == o.dev && ino == o.ino; }
};

std::optional<Identity> identity_of(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return std::nullopt;  // follows symlinks
  return Identity{st.st_dev, st.st_ino};
}

/// The directory a path's last component would be created in.
fs::path parent_of(const fs::path& p) {
  const fs::path parent = p.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

/// OUT resolved through symlinks as far as it exists (a dangling symlink is followed to where
/// its target would be created).
fs::path resolve(const fs::path& out) {
  std::error_code ec;
  fs::path p = out;
  for (int hops = 0; hops < 40; ++hops) {
    if (!fs::is_symlink(p, ec)) break;
    const fs::path target = fs::read_symlink(p, ec);
    if (ec) break;
    p = target.is_absolute() ? target : parent_of(p) / target;
  }
  return p;
}

}  // namespace

void refuse_database_output(const fs::path& out, const fs::path& db) {
  static const char* const kSuffixes[] = {"", "-wal", "-shm", "-journal", ".lock"};
  // Every spelling SQLite may use for the companions: the path as given and the resolved one.
  std::vector<fs::path> protected_paths;
  std::error_code ec;
  const fs::path canonical_db = fs::weakly_canonical(db, ec);
  for (const fs::path& base : {db, ec ? db : canonical_db}) {
    for (const char* suffix : kSuffixes) protected_paths.emplace_back(base.string() + suffix);
  }
  const auto refuse = [&](const fs::path& hit) {
    throw OutputRefused(
        "--out " + out.string() + ": is the database " +
        (hit.string() == db.string() ? db.string() : hit.string() + " of " + db.string()) +
        "; expected a new file (the export would destroy the database)");
  };
  const fs::path target = resolve(out);
  if (const auto out_id = identity_of(target)) {
    for (const auto& p : protected_paths) {
      if (const auto id = identity_of(p); id && *id == *out_id) refuse(p);
    }
    return;
  }
  // OUT does not exist yet: the same directory and name as a companion that does not exist
  // either (a -wal that SQLite would create later).
  const auto out_dir = identity_of(parent_of(target));
  if (!out_dir) return;  // the write will fail and say why
  for (const auto& p : protected_paths) {
    if (p.filename() != target.filename()) continue;
    if (const auto dir = identity_of(parent_of(p)); dir && *dir == *out_dir) refuse(p);
  }
}

namespace {

void write_all(int fd, std::string_view text, const std::string& name) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      throw OutputError(name + ": write failed: " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

OutputFile::OutputFile(const fs::path& out) : out_(out), target_(resolve(out)) {
  struct stat st {};
  const bool exists = ::stat(target_.c_str(), &st) == 0;
  if (exists && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) throw OutputError(out.string() + ": is a directory");
    fd_ = ::open(target_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw OutputError(out.string() + ": cannot write: " + std::strerror(errno));
    return;
  }
  const mode_t mode = exists ? (st.st_mode & 07777) : 0666;  // 0666 & ~umask for a new file
  std::string tmpl =
      (parent_of(target_) / ("." + target_.filename().string() + ".XXXXXX")).string();
  fd_ = ::mkostemp(tmpl.data(), O_CLOEXEC);
  if (fd_ < 0) throw OutputError(out.string() + ": cannot write: " + std::strerror(errno));
  temporary_ = tmpl;
  if (exists) {
    [[maybe_unused]] const int rc = ::fchmod(fd_, mode);
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    [[maybe_unused]] const int rc = ::fchmod(fd_, mode & ~mask);
  }
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!temporary_.empty()) ::unlink(temporary_.c_str());
}

void OutputFile::write(std::string_view text) {
  if (fd_ < 0) throw OutputError(out_.string() + ": write after commit");
  write_all(fd_, text, out_.string());
}

void OutputFile::commit() {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (temporary_.empty()) {  // written in place (a FIFO, a device)
    if (::close(fd) != 0) {
      throw OutputError(out_.string() + ": write failed: " + std::strerror(errno));
    }
    return;
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    throw OutputError(out_.string() + ": write failed: " + std::strerror(err));
  }
  if (::close(fd) != 0) {
    throw OutputError(out_.string() + ": write failed: " + std::strerror(errno));
  }
  if (::rename(temporary_.c_str(), target_.c_str()) != 0) {
    throw OutputError(out_.string() + ": cannot replace: " + std::strerror(errno));
  }
  temporary_.clear();
}

void write_output_file(const fs::path& out, const std::string& text) {
  OutputFile file(out);
  file.write(text);
  file.commit();
}

void write_stdout(std::string_view text) {
  std::cout.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (std::cout.fail()) flush_stdout_or_throw();
}

void flush_stdout_or_throw() {
  errno = 0;
  std::cout.flush();
  const bool cout_failed = std::cout.fail();
  const int cout_errno = errno;
  errno = 0;
  const bool stdio_failed = std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  int err = cout_errno != 0 ? cout_errno : errno;
  if (cout_failed || stdio_failed) {
    // The errno of the write that failed (inside an earlier <<) is gone by now: one more byte on
    // the descriptor (the output is broken anyway) tells why.
    errno = 0;
    if (::write(STDOUT_FILENO, "\n", 1) < 0) err = errno;
    throw OutputError(std::string("stdout: write failed: ") +
                      (err != 0 ? std::strerror(err) : "output error"));
  }
}

}  // namespace rheo

namespace rheo {

void replace_output_file(const fs::path& out, const std::string& text) {
  struct stat st {};
  if (::lstat(out.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
    throw OutputError(out.string() +
                      ": exists and is not a regular file; expected a file to "
                      "replace");
  std::string tmpl = (parent_of(out) / ("." + out.filename().string() + ".XXXXXX")).string();
  const int fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
  if (fd < 0) throw OutputError(out.string() + ": cannot write: " + std::strerror(errno));
  const mode_t mask = ::umask(0);
  ::umask(mask);
  [[maybe_unused]] const int rc = ::fchmod(fd, 0666 & ~mask);
  try {
    write_all(fd, text, out.string());
    if (::fsync(fd) != 0)
      throw OutputError(out.string() + ": write failed: " + std::strerror(errno));
  } catch (...) {
    ::close(fd);
    ::unlink(tmpl.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmpl.c_str());
    throw OutputError(out.string() + ": write failed: " + std::strerror(err));
  }
  // rename() replaces the name: a symbolic link there goes, the file it pointed to stays.
  if (::rename(tmpl.c_str(), out.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmpl.c_str());
    throw OutputError(out.string() + ": cannot replace: " + std::strerror(err));
  }
}

}  // namespace rheo

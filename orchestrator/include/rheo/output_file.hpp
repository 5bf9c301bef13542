#pragma once
// Writing command output without damaging what is there: exports never land on the database
// they were read from, replace their target in one rename, and report a full disk or a full
// stdout instead of exiting 0 with a truncated file.
#include <filesystem>
#include <stdexcept>
#include <string>

namespace rheo {

/// An output path that must not be written (exit 2: bad input).
class OutputRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output that could not be written (exit 1: runtime failure).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws OutputRefused if writing OUT would overwrite the SQLite database DB or one of its
/// companion files (DB-wal, DB-shm, DB-journal, DB.lock). Compared by file identity (st_dev,
/// st_ino), not by name, so symlinks, hard links and other spellings of the path are caught;
/// an OUT that does not exist yet is compared by the identity of its directory and its name.
void refuse_database_output(const std::filesystem::path& out, const std::filesystem::path& db);

/// Writes TEXT to OUT. A regular file (or a new one) is written to a temporary file in OUT's
/// directory, flushed to disk and renamed over OUT, so OUT is either its old content or the
/// whole new one; anything else (a FIFO, /dev/stdout, /dev/null) is written in place. Throws
/// OutputError "OUT: write failed: No space left on device" and leaves no temporary file.
void write_output_file(const std::filesystem::path& out, const std::string& text);

/// Flushes stdout (std::cout and C stdio); throws OutputError "stdout: write failed: ..." when
/// something written earlier did not get out (a full disk, /dev/full, a closed pipe).
void flush_stdout_or_throw();

}  // namespace rheo

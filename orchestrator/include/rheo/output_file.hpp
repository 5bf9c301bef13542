#pragma once
// Writing command output without damaging what is there: exports never land on the database
// they were read from, replace their target in one rename, and report a full disk or a full
// stdout instead of exiting 0 with a truncated file.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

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

/// Writes TEXT to a new file renamed over the name OUT itself (flushed to disk first): a
/// symbolic link at OUT is replaced, never written through, and OUT is its old content or the
/// whole new one. For the files `report` and `plot` write into a folder. Throws OutputError
/// (also for an OUT that is a FIFO, a device or a directory) and leaves no temporary file.
void replace_output_file(const std::filesystem::path& out, const std::string& text);

/// write_output_file() in pieces, for output of any size: the constructor opens the temporary
/// file beside OUT (or OUT itself when it is not a regular file), write() appends, commit()
/// flushes to disk and renames over OUT. Destroyed without commit() (an error midway), it
/// removes the temporary file: OUT keeps its old content. Throws OutputError like
/// write_output_file().
class OutputFile {
 public:
  explicit OutputFile(const std::filesystem::path& out);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  void write(std::string_view text);
  void commit();

 private:
  std::filesystem::path out_;     ///< as given, for messages
  std::filesystem::path target_;  ///< OUT through its symlinks
  std::string temporary_;         ///< "" once renamed, or when writing in place
  int fd_ = -1;
};

/// Writes TEXT to std::cout; throws OutputError "stdout: write failed: ..." as soon as the
/// stream has failed (a full disk, a closed pipe), so that a long output stops at once.
void write_stdout(std::string_view text);

/// Flushes stdout (std::cout and C stdio); throws OutputError "stdout: write failed: ..." when
/// something written earlier did not get out (a full disk, /dev/full, a closed pipe).
void flush_stdout_or_throw();

}  // namespace rheo

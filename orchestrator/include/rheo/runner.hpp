#pragma once
// The `rheosweep run` logic: campaign -> database -> recovery -> scheduling -> results.
// Reference: docs/cli.md ("run").
#include <chrono>
#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheo/backend_settings.hpp"

namespace rheo {

/// A runtime failure of `run` (exit code 1): database in use, unusable worker, store error...
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  std::filesystem::path campaign_file;
  std::filesystem::path db;
  int cores = 0;                            ///< -j; 0: the number of cores of this machine
  std::string backend = "local";            ///< "local" or "slurm"
  std::vector<std::string> worker_command;  ///< argv prefix of the worker, [0] an absolute path
  // The retry controls: a value given here (the command line) wins over the campaign's
  // backend.local setting (local backend), which wins over the default (run_controls).
  std::optional<int> max_attempts;              ///< per job and run; default 3
  std::optional<std::chrono::seconds> timeout;  ///< per job; default none
  std::chrono::milliseconds kill_grace{30000};
  std::optional<std::chrono::milliseconds> backoff_initial;  ///< first retry delay; default 2 s
  enum class Progress { automatic, live, plain } progress = Progress::automatic;
  /// Local backend: how a job with mpi_ranks > 1 is started; "{ranks}" is substituted and
  /// argv[0] is looked up on PATH. Open MPI's mpirun (Debian's); --oversubscribe lets a job
  /// wider than the machine run (alone) anyway.
  std::vector<std::string> mpi_launcher = {"mpirun", "--oversubscribe", "-np", "{ranks}"};
};

/// The retry controls a run uses: OPTIONS' value where given, else the campaign's
/// backend.local value (CAMPAIGN_LOCAL; the runner passes it for the local backend only), else
/// the default (3 attempts, no timeout, 2 s first retry delay).
struct RunControls {
  int max_attempts = 3;
  std::optional<std::chrono::seconds> timeout;
  std::chrono::milliseconds backoff_initial{2000};
};
RunControls run_controls(const RunOptions& options, const LocalSettings& campaign_local);

/// Where job directories live for database DB: "<DB>.jobs/" next to it (<DB>.jobs/<job_id>/).
std::filesystem::path jobs_root_for(const std::filesystem::path& db);

/// Exclusive writer lock of a database, held for the object's life and released by the kernel
/// if the process dies (even by SIGKILL). Keyed on the file's identity: an open-file-description
/// lock (F_OFD_SETLK) on byte kIdentityLockOffset of DB itself (created empty if absent), so
/// a symlink, a hard link or another spelling of the path meets the same lock; plus flock(2)
/// on "<DB resolved>.lock", which records the holder's pid. Destroy it after the Store.
class WriterLock {
 public:
  /// Throws RunError "DB is in use by another `rheosweep run` (pid N)" at once if held.
  explicit WriterLock(const std::filesystem::path& db);
  ~WriterLock();
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;

  /// The byte of the database file that carries the identity lock (SQLite locks bytes
  /// 0x40000000 .. 0x40000200 only).
  static constexpr long long kIdentityLockOffset = 1LL << 40;

 private:
  int fd_ = -1;     ///< "<DB>.lock" (flock)
  int db_fd_ = -1;  ///< DB itself (OFD lock)
};

/// The lock of the job trees a run writes into (issue 17): one `rheosweep run` per job tree,
/// whatever database it comes from. A copy of a database records the original's (absolute)
/// job directories, so two databases can name one tree; two runs there would start workers in
/// the same directories. A tree is identified by its lock file "<tree>/.rheosweep-run.lock"
/// (an open-file-description lock on it, so every path to the tree meets the same lock); the
/// holder writes its pid and database there for the message. Released with the object or by
/// the kernel when the process dies.
class JobTreeLock {
 public:
  /// DB names the database of this run in the lock file.
  explicit JobTreeLock(const std::filesystem::path& db);
  ~JobTreeLock();
  JobTreeLock(const JobTreeLock&) = delete;
  JobTreeLock& operator=(const JobTreeLock&) = delete;

  /// Holds the job tree TREE (a directory holding job directories) for this run, if it exists
  /// and is not held already. Throws RunError "job directory tree TREE is in use by another
  /// `rheosweep run` (pid N, database D)" at once if another run holds it.
  void hold(const std::filesystem::path& tree);

 private:
  std::filesystem::path db_;
  std::vector<int> fds_;
  std::vector<std::pair<unsigned long long, unsigned long long>> held_;  ///< (dev, inode)
  std::set<std::string> examined_;  ///< paths hold() has looked at
};

/// Runs the campaign to completion (or until SIGINT/SIGTERM). Returns the exit code: 0 every
/// job of the campaign has a result, 1 some job failed, 130/143 stopped by SIGINT/SIGTERM.
/// Throws CampaignError (bad campaign: exit 2) and RunError / StoreError (exit 1).
int run_campaign(const RunOptions& options);

/// Resolves the worker executable: EXPLICIT if given, else $RHEOSWEEP_WORKER, else
/// `rheosweep-worker` next to the running executable, else on PATH. Throws RunError listing
/// what was tried.
std::filesystem::path find_worker(const std::optional<std::filesystem::path>& explicit_path);

}  // namespace rheo

#pragma once
// Backend settings: the campaign's `backend` object (docs/campaigns.md, docs/slurm.md) read
// once into typed values, here and nowhere else. load_campaign validates it with these
// functions (Campaign::settings); the runner and the executors use the result. The JSON Schema
// (schemas/campaign.schema.json) checks only the shape (keys, types, number ranges); every rule
// that relates values (size classes in ascending max_N, mpi_ranks <= cores, a time limit
// longer than the checkpoint signal lead, every state fitting a class) is in
// backend_settings.cpp.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rheo {

/// `backend.local`: the local executor's controls. Each is optional; the command line
/// (--max-attempts, --timeout, --retry-delay) wins over it, and the built-in defaults apply
/// when neither gives a value (RunOptions, docs/cli.md).
struct LocalSettings {
  std::optional<std::chrono::seconds> job_timeout;         ///< job_timeout_s (> 0), rounded up
  std::optional<int> max_attempts;                         ///< max_attempts (1..100)
  std::optional<std::chrono::milliseconds> retry_backoff;  ///< retry_backoff_s (>= 0)
  bool operator==(const LocalSettings&) const = default;
};

/// Resources for the jobs of one size class: all jobs with N <= max_N (the first matching
/// class in ascending max_N order; jobs above every class use the last one).
struct SlurmSizeClass {
  std::int64_t max_N = 0;
  std::string time_limit = "01:00:00";  ///< Slurm syntax: "MM", "HH:MM:SS", "D-HH:MM:SS"
  int cores = 1;                        ///< CPUs of the allocation (>= mpi_ranks)
  int mpi_ranks = 1;                    ///< worker processes; > 1 runs under mpi_launcher
};

struct SlurmSettings {
  std::string partition;                  ///< --partition (empty: the cluster's default)
  std::string account;                    ///< --account (empty: the user's default)
  std::string qos;                        ///< --qos (empty: the association's default)
  std::vector<std::string> extra_sbatch;  ///< extra sbatch options, e.g. "--qos=short"
  /// Jobs whose class time limit is at most this many seconds, with one MPI rank, are packed:
  /// the launches between two polls go together, per size class. 0 disables packing.
  std::int64_t pack_max_seconds = 3600;
  /// How packed jobs go together: "array" (one job array, a task per job) or "allocation"
  /// (one allocation of pack_slots cores running its jobs one after another on each core,
  /// lasting at most pack_max_seconds: for many runs much shorter than Slurm's start-up cost).
  std::string pack_mode = "array";
  int pack_slots = 8;  ///< cores of one packed allocation
  /// A pack is submitted once its first job has waited this long for others to join it, or
  /// when it is full (max_array_size tasks, or a full allocation).
  double pack_wait_s = 5.0;
  std::size_t max_array_size = 1000;  ///< tasks per array (keep <= the cluster's MaxArraySize)
  std::vector<SlurmSizeClass> size_classes;  ///< sorted by max_N; at least one (a default)
  double poll_interval_s = 10.0;             ///< seconds between squeue calls
  int checkpoint_signal_lead_s = 300;        ///< SIGTERM this long before the time limit
  /// Prefix for ranks > 1; "{ranks}" and "{cores_per_rank}" are substituted.
  std::vector<std::string> mpi_launcher = {
      "srun", "--ntasks={ranks}", "--cpus-per-task={cores_per_rank}", "--kill-on-bad-exit=1"};
  /// Cores the scheduler may keep submitted at once (Executor::capacity()); 0: the partition's
  /// CPU count from sinfo at construction.
  int max_queued_cores = 0;
  /// Where job-array scripts and manifests go; empty: "<parent of the first job dir>/slurm".
  std::filesystem::path submissions_dir;
  /// How long a finished Slurm job may lack its slurm.exit_code file before the executor
  /// concludes from Slurm's state alone (shared filesystems publish files late).
  double exit_file_grace_s = 3.0;
  /// Command names or paths (for sites that wrap them).
  std::string sbatch = "sbatch", squeue = "squeue", scontrol = "scontrol", scancel = "scancel",
              sacct = "sacct", sinfo = "sinfo";
  std::string job_name_prefix = "rheo-";

  /// The class for a job with N particles: the first with N <= max_N; above every class the
  /// last one (a campaign refuses such a state, see size_class_issue); without classes one
  /// core, one rank, one hour.
  const SlurmSizeClass& size_class_for(std::int64_t N) const;
};

/// Parses a Slurm time limit ("30", "MM:SS", "HH:MM:SS", "D-HH", "D-HH:MM", "D-HH:MM:SS").
/// Throws std::invalid_argument.
std::chrono::seconds parse_slurm_time(const std::string& text);
/// Formats seconds as Slurm's "[D-]HH:MM:SS" (minutes rounded up: Slurm's granularity).
std::string format_slurm_time(std::chrono::seconds limit);

/// The whole `backend` object.
struct BackendSettings {
  LocalSettings local;
  SlurmSettings slurm;
};

/// One problem in the backend settings: WHERE is a JSON pointer from the campaign's root
/// ("/backend/slurm/size_classes/1/max_N").
struct SettingIssue {
  std::string where;
  std::string message;
};

/// Thrown by backend_settings_from_json; what() lists each issue as "WHERE: MESSAGE", one per
/// line.
class BackendSettingsError : public std::invalid_argument {
 public:
  explicit BackendSettingsError(std::vector<SettingIssue> issues);
  const std::vector<SettingIssue>& issues() const { return issues_; }

 private:
  std::vector<SettingIssue> issues_;
};

/// Reads BACKEND (a campaign's `backend` object; null or {} gives the defaults), appending
/// every problem found to ISSUES; the values of a bad field keep their defaults.
BackendSettings read_backend_settings(const nlohmann::json& backend,
                                      std::vector<SettingIssue>& issues);
/// Same; throws BackendSettingsError listing every problem.
BackendSettings backend_settings_from_json(const nlohmann::json& backend);
/// backend_settings_from_json(BACKEND).slurm, where BACKEND is the `backend` object
/// ({"slurm": {...}}) or the inner Slurm object itself.
SlurmSettings slurm_settings_from_json(const nlohmann::json& backend);

/// The rule every state of a campaign obeys when Slurm size classes are given: N fits a
/// class. Returns the message for a state of N particles that does not, else nullopt.
std::optional<std::string> size_class_issue(const SlurmSettings& settings, std::int64_t N);

}  // namespace rheo

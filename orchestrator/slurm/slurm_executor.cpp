// SlurmExecutor: sbatch submissions (single jobs and packed job arrays), file-based tracking
// of each job directory, squeue/scontrol/jobcomp/sacct for the Slurm side. See
// rheo/slurm_executor.hpp for the contract and docs/slurm.md for users.
#include "rheo/slurm_executor.hpp"

#include <pwd.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "command.hpp"
#include "rheo/protocol.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/util/substitute.hpp"

namespace rheo {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using slurm::CommandResult;
using slurm::run_command;

namespace {

constexpr const char* kJobIdFile = "slurm.job_id";
constexpr const char* kStartedFile = "slurm.started";
constexpr const char* kStdoutFile = "slurm.stdout";
constexpr const char* kStderrFile = "slurm.stderr";
constexpr const char* kSignalFile = "slurm.signal";
constexpr const char* kExitCodeFile = "slurm.exit_code";
constexpr const char* kWrapperFile = "slurm-job.sh";
constexpr const char* kBatchFile = "slurm-batch.sh";
constexpr const char* kPreviousDir = "slurm-previous";
constexpr const char* kClaimDir = "slurm.claim";
constexpr const char* kCancelFile = "slurm.cancel";
/// slurm.job_id while sbatch runs: "submitting <job name> <array index or -1>".
constexpr const char* kSubmittingMark = "submitting";
/// How long to wait for Slurm to call a job finished after its exit_code file appeared.
constexpr auto kStateAfterExitFile = std::chrono::seconds(30);
/// Smallest pause between two looks at the job directories.
constexpr auto kScanInterval = std::chrono::milliseconds(200);
/// Smallest pause between two squeue calls asked for before poll_interval_s is up.
constexpr auto kMinQueueRefresh = std::chrono::seconds(1);

std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'')
      quoted += "'\\''";
    else
      quoted += c;
  }
  return quoted + "'";
}

std::string trim(std::string text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const auto end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::optional<std::string> read_small_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// How long adopt() waits for an sbatch that an earlier orchestrator left running.
constexpr auto kOrphanSbatchWait = std::chrono::seconds(120);

/// Whether a process of this user still runs `sbatch --parsable SCRIPT` for a script naming
/// job NAME ("#SBATCH --job-name=NAME"): an sbatch started by an orchestrator that died while
/// it ran. sbatch outlives its parent and may still get the job accepted (a busy controller
/// makes it retry for minutes). Only this host's processes are seen.
bool sbatch_still_submitting(const std::string& name) {
  const std::string wanted = "#SBATCH --job-name=" + name + "\n";
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/proc", error)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() ||
        !std::all_of(pid.begin(), pid.end(), [](unsigned char c) { return std::isdigit(c) != 0; }))
      continue;
    struct stat owner {};
    if (::stat(entry.path().c_str(), &owner) != 0 || owner.st_uid != ::getuid()) continue;
    std::ifstream in(entry.path() / "cmdline", std::ios::binary);
    std::vector<std::string> argv;
    for (std::string arg; std::getline(in, arg, '\0');) argv.push_back(arg);
    if (std::find(argv.begin(), argv.end(), "--parsable") == argv.end()) continue;
    for (const auto& arg : argv) {
      if (arg.size() < 4 || arg.compare(arg.size() - 3, 3, ".sh") != 0) continue;
      const auto script = read_small_file(arg);
      if (script && script->find(wanted) != std::string::npos) return true;
    }
  }
  return false;
}

std::string current_user() {
  if (const passwd* entry = ::getpwuid(::geteuid())) return entry->pw_name;
  return std::to_string(::geteuid());
}

std::string first_line(const std::string& text) {
  const auto newline = text.find('\n');
  return trim(newline == std::string::npos ? text : text.substr(0, newline));
}

std::string command_error(const std::vector<std::string>& argv, const CommandResult& result) {
  std::string message = trim(result.err);
  if (message.empty()) message = trim(result.out);
  if (message.empty()) message = "exit status " + std::to_string(result.status);
  return slurm::join_command(argv) + ": " + message;
}

/// An sbatch failure that waiting may fix (controller busy or unreachable).
bool is_transient_sbatch_error(const std::string& message) {
  for (const char* pattern :
       {"Socket timed out", "Unable to contact", "temporarily", "Resource temporarily", "try again",
        "Connection refused", "QOSMaxSubmitJob", "AssocMaxSubmitJob", "MaxSubmit"})
    if (message.find(pattern) != std::string::npos) return true;
  return false;
}

/// "KEY=VALUE KEY=VALUE" (scontrol, jobcomp/filetxt) -> the VALUE of KEY, or "".
std::string field_value(const std::string& record, const std::string& key) {
  std::size_t at = 0;
  const std::string needle = key + "=";
  while ((at = record.find(needle, at)) != std::string::npos) {
    if (at == 0 || record[at - 1] == ' ' || record[at - 1] == '\n') {
      const auto begin = at + needle.size();
      const auto end = record.find_first_of(" \n", begin);
      return record.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    }
    at += needle.size();
  }
  return "";
}

/// "CANCELLED by 0" (sacct) -> "CANCELLED".
std::string state_word(const std::string& state) {
  const auto space = state.find(' ');
  return space == std::string::npos ? state : state.substr(0, space);
}

}  // namespace

struct SlurmExecutor::Impl {
  struct Launch {
    LaunchId id = 0;
    std::string job_id;
    fs::path job_dir;
    std::string external_id;  ///< empty until submitted
    std::string time_limit;   ///< as submitted ("00:05:00")
    bool packed = false;
    bool in_allocation = false;  ///< packed into a shared allocation (pack_mode "allocation")
    std::size_t size_class = 0;
    bool submitted = false;
    bool started = false;
    bool terminate_requested = false;
    bool kill_requested = false;
    bool dropped = false;  ///< terminated before submission
    std::string dropped_reason = "terminated before submission to Slurm";
    std::optional<std::string> submit_error;
    bool submit_error_transient = false;
    std::uint64_t offset = 0;
    std::string slurm_state;  ///< last state seen in squeue/scontrol/jobcomp/sacct
    std::string slurm_reason;
    bool seen_in_queue = false;
    bool gone_from_queue = false;
    Clock::time_point submitted_at{};
    std::optional<Clock::time_point> exit_file_seen;
    std::optional<Clock::time_point> finished_without_file;
  };

  SlurmSettings settings;
  std::string user = current_user();
  LaunchId next_id = 1;
  std::map<LaunchId, Launch> launches;                  ///< not yet reported exited
  std::multimap<std::string, LaunchId> by_external_id;  ///< shared by a packed allocation
  struct PendingPack {
    std::vector<LaunchId> ids;
    Clock::time_point since{};  ///< when the first of them was launched
  };
  std::map<std::size_t, PendingPack> pending_packs;  ///< by size class
  int capacity_cores = 1;
  std::size_t submission_count = 0;
  std::uint64_t array_sequence = 0;
  Clock::time_point last_scan{};
  Clock::time_point last_queue_refresh{};
  bool queue_refresh_wanted = false;
  std::optional<bool> sacct_available;
  std::optional<fs::path> jobcomp_file;  ///< resolved lazily; empty path: none
  bool jobcomp_resolved = false;

  explicit Impl(SlurmSettings s) : settings(std::move(s)) {
    std::sort(settings.size_classes.begin(), settings.size_classes.end(),
              [](const auto& a, const auto& b) { return a.max_N < b.max_N; });
    if (settings.max_queued_cores > 0) {
      capacity_cores = settings.max_queued_cores;
    } else {
      capacity_cores = query_partition_cpus();
    }
    array_sequence =
        static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count());
  }

  int query_partition_cpus() const {
    std::vector<std::string> argv{settings.sinfo, "-h", "-o", "%P %C"};
    if (!settings.partition.empty()) argv.insert(argv.end(), {"-p", settings.partition});
    const auto result = run_command(argv);
    if (!result.ok()) throw std::runtime_error(command_error(argv, result));
    std::istringstream lines(result.out);
    std::string line, chosen;
    while (std::getline(lines, line)) {
      std::istringstream fields(line);
      std::string partition, cpus;
      fields >> partition >> cpus;
      if (chosen.empty() || (!partition.empty() && partition.back() == '*')) chosen = cpus;
    }
    // %C is "allocated/idle/other/total".
    const auto slash = chosen.rfind('/');
    if (slash == std::string::npos)
      throw std::runtime_error(slurm::join_command(argv) + ": no partition found" +
                               (settings.partition.empty() ? "" : " named " + settings.partition));
    return std::max(1, std::stoi(chosen.substr(slash + 1)));
  }

  // --- preparing and submitting ------------------------------------------------------------

  static void move_previous_attempt(const fs::path& job_dir) {
    const fs::path previous = job_dir / kPreviousDir;
    std::vector<fs::path> files;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(job_dir, error)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("slurm.", 0) == 0 || name.rfind("slurm-", 0) == 0)
        if (name != kPreviousDir) files.push_back(entry.path());
    }
    if (files.empty()) return;
    fs::remove_all(previous);
    fs::create_directories(previous);
    for (const auto& file : files) fs::rename(file, previous / file.filename());
  }

  std::vector<std::string> launcher_prefix(int ranks, int cores) const {
    if (ranks <= 1) return {};
    return util::substitute_all(settings.mpi_launcher,
                                {{"{ranks}", std::to_string(ranks)},
                                 {"{cores_per_rank}", std::to_string(std::max(1, cores / ranks))}});
  }

  static void write_wrapper(const Launch& launch, const std::vector<std::string>& command) {
    std::string quoted;
    for (const auto& arg : command) quoted += (quoted.empty() ? "" : " ") + shell_quote(arg);
    std::ostringstream script;
    script << "#!/bin/bash\n"
           << "# rheosweep: runs the worker of job " << launch.job_id << " under Slurm and\n"
           << "# records its start, stdout, SIGTERM and exit status in this directory.\n"
           << "cd " << shell_quote(launch.job_dir.string()) << " || exit 97\n"
           << "if [[ -n ${SLURM_ARRAY_JOB_ID:-} ]]; then "
              "id=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}; else id=${SLURM_JOB_ID:-none}; "
              "fi\n"
           << "term=0\n"
           << "worker=\n"
           << "trap 'term=1; printf \"TERM %s\\n\" \"$(date +%s)\" > " << kSignalFile
           << "; [[ -n $worker ]] && kill -TERM \"$worker\" 2>/dev/null' TERM\n"
           << quoted << " > " << kStdoutFile << " 2> " << kStderrFile << " &\n"
           << "worker=$!\n"
           << "if [[ -n ${RHEO_SLURM_WATCH_CANCEL:-} ]]; then  # packed allocation: "
              "slurm.cancel stops this worker\n"
           << "  ( while kill -0 \"$worker\" 2>/dev/null; do\n"
           << "      if [[ -s " << kCancelFile << " ]]; then sig=$(<" << kCancelFile << "); rm -f "
           << kCancelFile << "; kill -\"$sig\" \"$worker\" 2>/dev/null; fi\n"
           << "      sleep 1\n"
           << "    done ) &\n"
           << "fi\n"
           << "printf '%s %s %s %s\\n' \"$id\" \"$(hostname)\" \"$worker\" \"$(date +%s)\" > "
           << kStartedFile << ".tmp && mv -f " << kStartedFile << ".tmp " << kStartedFile << "\n"
           << "wait \"$worker\"; rc=$?\n"
           << "# A trap interrupts wait (status > 128): wait again for the worker's own status.\n"
           << "while (( term == 1 && rc > 128 )); do term=2; wait \"$worker\"; s=$?; "
              "(( s == 127 )) && break; rc=$s; done\n"
           << "printf '%s\\n' \"$rc\" > " << kExitCodeFile << ".tmp && mv -f " << kExitCodeFile
           << ".tmp " << kExitCodeFile << "\n"
           << "exit \"$rc\"\n";
    util::write_file_atomically(launch.job_dir / kWrapperFile, script.str());
  }

  std::string sbatch_header(const std::string& name, const std::string& time_limit, int ranks,
                            int cores, const fs::path& output, const fs::path& chdir) const {
    std::ostringstream header;
    header << "#!/bin/bash\n"
           << "#SBATCH --job-name=" << name << "\n"
           << "#SBATCH --time=" << time_limit << "\n"
           << "#SBATCH --ntasks=" << ranks << "\n"
           << "#SBATCH --cpus-per-task=" << std::max(1, cores / std::max(1, ranks)) << "\n"
           << "#SBATCH --signal=B:TERM@" << settings.checkpoint_signal_lead_s << "\n"
           << "#SBATCH --no-requeue\n"
           << "#SBATCH --output=" << output.string() << "\n"
           << "#SBATCH --chdir=" << chdir.string() << "\n";
    if (!settings.partition.empty()) header << "#SBATCH --partition=" << settings.partition << "\n";
    if (!settings.account.empty()) header << "#SBATCH --account=" << settings.account << "\n";
    if (!settings.qos.empty()) header << "#SBATCH --qos=" << settings.qos << "\n";
    for (const auto& option : settings.extra_sbatch) header << "#SBATCH " << option << "\n";
    return header.str();
  }

  /// Runs sbatch on SCRIPT; returns the job id. Throws std::runtime_error with sbatch's words.
  std::string sbatch(const fs::path& script, bool& transient) {
    const std::vector<std::string> argv{settings.sbatch, "--parsable", script.string()};
    const auto result = run_command(argv);
    ++submission_count;
    const std::string id = first_line(result.out.substr(0, result.out.find(';')));
    if (!result.ok() || id.empty()) {
      const std::string message = command_error(argv, result);
      transient = is_transient_sbatch_error(message);
      throw std::runtime_error(message);
    }
    return id;
  }

  void mark_submitted(Launch& launch, const std::string& external_id) {
    launch.external_id = external_id;
    launch.submitted = true;
    launch.submitted_at = Clock::now();
    by_external_id.emplace(external_id, launch.id);
    util::write_file_atomically(launch.job_dir / kJobIdFile, external_id + "\n");
  }

  /// Written before sbatch runs, so that an orchestrator dying between sbatch's acceptance
  /// and the id being written can still find the job (adopt() looks the unique name up).
  static void mark_submitting(const Launch& launch, const std::string& name, long index) {
    util::write_file_atomically(
        launch.job_dir / kJobIdFile,
        std::string(kSubmittingMark) + " " + name + " " + std::to_string(index) + "\n");
  }

  void submit_single(Launch& launch, int ranks, int cores) {
    const std::string name =
        settings.job_name_prefix + launch.job_id + "." + std::to_string(++array_sequence);
    const fs::path script = launch.job_dir / kBatchFile;
    util::write_file_atomically(
        script, sbatch_header(name, launch.time_limit, ranks, cores,
                              launch.job_dir / "slurm-%j.log", launch.job_dir) +
                    "exec /bin/bash " + shell_quote((launch.job_dir / kWrapperFile).string()) +
                    "\n");
    bool transient = false;
    mark_submitting(launch, name, -1);
    try {
      mark_submitted(launch, sbatch(script, transient));
    } catch (const std::runtime_error&) {
      std::error_code ignored;
      fs::remove(launch.job_dir / kJobIdFile, ignored);
      throw;
    }
  }

  fs::path submissions_dir_for(const Launch& first) const {
    if (!settings.submissions_dir.empty()) return settings.submissions_dir;
    return first.job_dir.parent_path() / "slurm";
  }

  /// Submits every pending pack as job arrays of at most max_array_size tasks.
  void flush_packs() {
    const auto now = Clock::now();
    const auto wait = std::chrono::duration<double>(settings.pack_wait_s);
    const bool allocation = settings.pack_mode == "allocation";
    for (auto pack = pending_packs.begin(); pack != pending_packs.end();) {
      const std::size_t class_index = pack->first;
      std::vector<LaunchId> live;
      for (const auto id : pack->second.ids)
        if (launches.count(id) != 0 && !launches.at(id).dropped) live.push_back(id);
      if (live.empty()) {
        pack = pending_packs.erase(pack);
        continue;
      }
      const std::size_t chunk = allocation ? allocation_capacity(live) : settings.max_array_size;
      if (now - pack->second.since < wait && live.size() < chunk) {
        ++pack;  // more launches may join it
        continue;
      }
      for (std::size_t begin = 0; begin < live.size(); begin += chunk) {
        const std::size_t end = std::min(live.size(), begin + chunk);
        const std::vector<LaunchId> part(live.begin() + static_cast<long>(begin),
                                         live.begin() + static_cast<long>(end));
        if (allocation)
          submit_allocation(part);
        else
          submit_array(class_index, part);
      }
      pack = pending_packs.erase(pack);
    }
  }

  void submit_array(std::size_t class_index, const std::vector<LaunchId>& ids) {
    Launch& first = launches.at(ids.front());
    const fs::path dir = submissions_dir_for(first);
    const std::string stem = "array-" + std::to_string(++array_sequence);
    try {
      fs::create_directories(dir);
      std::string manifest;
      for (const auto id : ids) manifest += launches.at(id).job_dir.string() + "\n";
      util::write_file_atomically(dir / (stem + ".dirs"), manifest);
      const std::string name = settings.job_name_prefix + "pack." + std::to_string(array_sequence);
      std::string script =
          sbatch_header(name, first.time_limit, 1, 1, dir / (stem + "-%a.log"), dir);
      script += "#SBATCH --array=0-" + std::to_string(ids.size() - 1) + "\n";
      script += "job_dir=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " +
                shell_quote((dir / (stem + ".dirs")).string()) + ")\n";
      script += "exec /bin/bash \"$job_dir/" + std::string(kWrapperFile) + "\"\n";
      util::write_file_atomically(dir / (stem + ".sh"), script);
      bool transient = false;
      for (std::size_t i = 0; i < ids.size(); ++i)
        mark_submitting(launches.at(ids[i]), name, static_cast<long>(i));
      try {
        const std::string array_id = sbatch(dir / (stem + ".sh"), transient);
        for (std::size_t i = 0; i < ids.size(); ++i)
          mark_submitted(launches.at(ids[i]), array_id + "_" + std::to_string(i));
        spdlog::debug("slurm: array {} ({} jobs, size class {})", array_id, ids.size(),
                      class_index);
      } catch (const std::runtime_error& error) {
        fail_unsubmitted(ids, error.what(), transient);
      }
    } catch (const fs::filesystem_error& error) {
      fail_unsubmitted(ids, error.what(), false);
    } catch (const std::runtime_error& error) {
      fail_unsubmitted(ids, error.what(), false);
    }
  }

  /// Jobs per packed allocation: pack_slots lanes, each running as many jobs one after
  /// another as fit in pack_max_seconds at the class's time limit (at least one).
  std::size_t allocation_capacity(const std::vector<LaunchId>& ids) const {
    const auto limit = parse_slurm_time(launches.at(ids.front()).time_limit).count();
    const auto per_lane =
        std::max<std::int64_t>(1, settings.pack_max_seconds / std::max<std::int64_t>(1, limit));
    return static_cast<std::size_t>(settings.pack_slots) * static_cast<std::size_t>(per_lane);
  }

  /// One allocation of up to pack_slots cores; lane k runs jobs k, k + slots, ... in turn.
  /// Each job is claimed (mkdir slurm.claim) before it starts, so the orchestrator can
  /// withdraw one that has not started; SIGTERM to the batch shell stops new starts and is
  /// passed to the running wrappers (their workers checkpoint).
  void submit_allocation(const std::vector<LaunchId>& ids) {
    Launch& first = launches.at(ids.front());
    const fs::path dir = submissions_dir_for(first);
    const std::string stem = "alloc-" + std::to_string(++array_sequence);
    const std::size_t slots = std::min(ids.size(), static_cast<std::size_t>(settings.pack_slots));
    const auto per_lane = (ids.size() + slots - 1) / slots;
    const auto limit = std::chrono::seconds(parse_slurm_time(first.time_limit).count() *
                                            static_cast<std::int64_t>(per_lane));
    const std::string time_limit = format_slurm_time(limit);
    try {
      fs::create_directories(dir);
      std::string manifest;
      for (const auto id : ids) manifest += launches.at(id).job_dir.string() + "\n";
      util::write_file_atomically(dir / (stem + ".dirs"), manifest);
      const std::string name = settings.job_name_prefix + "alloc." + std::to_string(array_sequence);
      std::string script = sbatch_header(name, time_limit, static_cast<int>(slots),
                                         static_cast<int>(slots), dir / (stem + ".log"), dir);
      script += "mapfile -t dirs < " + shell_quote((dir / (stem + ".dirs")).string()) + "\n";
      script += "slots=" + std::to_string(slots) + "\n";
      script +=
          "run_lane() {\n"
          "  local lane=$1 i stop=0 wrapper=\n"
          "  trap 'stop=1; [[ -n $wrapper ]] && kill -TERM \"$wrapper\" 2>/dev/null' TERM\n"
          "  for ((i = lane; i < ${#dirs[@]}; i += slots)); do\n"
          "    ((stop)) && break\n"
          "    mkdir \"${dirs[i]}/" +
          std::string(kClaimDir) +
          "\" 2>/dev/null || continue\n"
          "    RHEO_SLURM_WATCH_CANCEL=1 /bin/bash \"${dirs[i]}/" +
          std::string(kWrapperFile) +
          "\" &\n"
          "    wrapper=$!\n"
          "    wait \"$wrapper\"; while kill -0 \"$wrapper\" 2>/dev/null; do wait \"$wrapper\"; "
          "done\n"
          "    wrapper=\n"
          "  done\n"
          "}\n"
          "lanes=()\n"
          "trap 'for p in \"${lanes[@]}\"; do kill -TERM \"$p\" 2>/dev/null; done' TERM\n"
          "for ((lane = 0; lane < slots; ++lane)); do run_lane \"$lane\" & lanes+=($!); done\n"
          "wait; while [[ -n $(jobs -rp) ]]; do wait; done\n"
          "exit 0\n";
      util::write_file_atomically(dir / (stem + ".sh"), script);
      bool transient = false;
      for (const auto id : ids) mark_submitting(launches.at(id), name, -1);
      try {
        const std::string allocation_id = sbatch(dir / (stem + ".sh"), transient);
        for (const auto id : ids) {
          Launch& launch = launches.at(id);
          launch.in_allocation = true;
          launch.time_limit = time_limit;
          mark_submitted(launch, allocation_id);
        }
      } catch (const std::runtime_error& error) {
        fail_unsubmitted(ids, error.what(), transient);
      }
    } catch (const std::runtime_error& error) {
      fail_unsubmitted(ids, error.what(), false);
    }
  }

  void fail_unsubmitted(const std::vector<LaunchId>& ids, const std::string& message,
                        bool transient) {
    for (const auto id : ids) {
      Launch& launch = launches.at(id);
      if (launch.submitted) continue;
      std::error_code ignored;
      fs::remove(launch.job_dir / kJobIdFile, ignored);
      launch.submit_error = message;
      launch.submit_error_transient = transient;
    }
  }

  // --- watching ---------------------------------------------------------------------------

  /// Reads new complete lines of slurm.stdout (all of it, partial last line too, when FINAL).
  void read_lines(Launch& launch, bool final, std::vector<ExecutorEvent>& events) {
    std::error_code no_file;
    const auto on_disk = fs::file_size(launch.job_dir / kStdoutFile, no_file);
    if (no_file || on_disk <= launch.offset) return;  // the common case: nothing new, no open()
    std::ifstream in(launch.job_dir / kStdoutFile, std::ios::binary);
    if (!in) return;
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::uint64_t>(in.tellg());
    if (size <= launch.offset) return;
    in.seekg(static_cast<std::streamoff>(launch.offset));
    std::string chunk(size - launch.offset, '\0');
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    chunk.resize(static_cast<std::size_t>(in.gcount()));
    std::size_t begin = 0;
    while (true) {
      const auto newline = chunk.find('\n', begin);
      if (newline == std::string::npos) break;
      events.push_back(line_event(launch, chunk.substr(begin, newline - begin)));
      begin = newline + 1;
    }
    if (final && begin < chunk.size()) {
      events.push_back(line_event(launch, chunk.substr(begin)));
      begin = chunk.size();
    }
    launch.offset += begin;
  }

  static ExecutorEvent line_event(const Launch& launch, std::string text) {
    ExecutorEvent event;
    event.kind = ExecutorEvent::Kind::line;
    event.id = launch.id;
    event.text = std::move(text);
    event.external_id = launch.external_id;
    return event;
  }

  void check_started(Launch& launch, std::vector<ExecutorEvent>& events) {
    if (launch.started) return;
    const auto text = read_small_file(launch.job_dir / kStartedFile);
    if (!text) return;
    std::istringstream fields(*text);
    std::string slurm_id, host;
    std::int64_t pid = 0;
    fields >> slurm_id >> host >> pid;
    if (slurm_id != launch.external_id) return;  // an earlier attempt's marker
    launch.started = true;
    ExecutorEvent event;
    event.kind = ExecutorEvent::Kind::started;
    event.id = launch.id;
    event.pid = pid;
    event.host = host;
    event.external_id = launch.external_id;
    events.push_back(std::move(event));
  }

  void refresh_queue() {
    last_queue_refresh = Clock::now();
    queue_refresh_wanted = false;
    const std::vector<std::string> argv{settings.squeue, "-h", "-r", "-t", "all", "-u", user, "-o",
                                        "%i|%T|%l|%r"};
    const auto result = run_command(argv);
    if (!result.ok()) {
      spdlog::warn("slurm: {}", command_error(argv, result));
      return;
    }
    std::set<std::string> present;
    std::istringstream lines(result.out);
    std::string line;
    while (std::getline(lines, line)) {
      std::istringstream fields(line);
      std::string id, state, limit, reason;
      std::getline(fields, id, '|');
      std::getline(fields, state, '|');
      std::getline(fields, limit, '|');
      std::getline(fields, reason);
      const auto [first, last] = by_external_id.equal_range(id);
      for (auto it = first; it != last; ++it) {
        auto launch = launches.find(it->second);
        if (launch == launches.end()) continue;
        present.insert(id);
        launch->second.slurm_state = state_word(state);
        launch->second.slurm_reason = reason;
        launch->second.seen_in_queue = true;
        if (!limit.empty() && limit != "UNLIMITED" && limit != "INVALID") {
          try {  // squeue prints "1:00" for one minute: show it as sbatch --time was given
            launch->second.time_limit = format_slurm_time(parse_slurm_time(limit));
          } catch (const std::invalid_argument&) {
            launch->second.time_limit = limit;
          }
        }
      }
    }
    for (auto& [id, launch] : launches) {
      if (!launch.submitted || present.count(launch.external_id) != 0) continue;
      // Slurm knows every job it accepted until MinJobAge after its end: absent from a
      // snapshot taken after the submission means it was purged.
      if (launch.submitted_at < last_queue_refresh) launch.gone_from_queue = true;
    }
  }

  /// For a job squeue no longer lists: scontrol, then jobcomp/filetxt, then sacct.
  void look_up_finished_state(Launch& launch) {
    {
      const std::vector<std::string> argv{settings.scontrol, "-o", "show", "job",
                                          launch.external_id};
      const auto result = run_command(argv);
      if (result.ok()) {
        const std::string state = field_value(result.out, "JobState");
        if (!state.empty()) {
          launch.slurm_state = state;
          return;
        }
      }
    }
    if (const auto record = find_jobcomp_record(launch.external_id)) {
      launch.slurm_state = field_value(*record, "JobState");
      return;
    }
    if (sacct_available.value_or(true)) {
      const std::vector<std::string> argv{settings.sacct, "-n",    "-X", "-P",
                                          "-o",           "State", "-j", launch.external_id};
      const auto result = run_command(argv);
      sacct_available = result.ok();
      if (result.ok() && !trim(result.out).empty()) {
        launch.slurm_state = state_word(first_line(result.out));
        return;
      }
    }
    launch.slurm_state.clear();
  }

  std::optional<std::string> find_jobcomp_record(const std::string& external_id) {
    resolve_jobcomp();
    if (!jobcomp_file) return std::nullopt;
    std::ifstream in(*jobcomp_file);
    std::string line;
    std::optional<std::string> found;
    const auto underscore = external_id.find('_');
    while (std::getline(in, line)) {
      const bool match =
          underscore == std::string::npos
              ? field_value(line, "JobId") == external_id &&
                    field_value(line, "ArrayTaskId").empty()
              : field_value(line, "ArrayJobId") == external_id.substr(0, underscore) &&
                    field_value(line, "ArrayTaskId") == external_id.substr(underscore + 1);
      if (match) found = line;  // the last record wins
    }
    return found;
  }

  void resolve_jobcomp() {
    if (!jobcomp_resolved) {
      jobcomp_resolved = true;
      const std::vector<std::string> argv{settings.scontrol, "show", "config"};
      const auto result = run_command(argv);
      std::string type, location;
      std::istringstream lines(result.out);
      std::string line;
      while (std::getline(lines, line)) {
        const auto equals = line.find('=');
        if (equals == std::string::npos) continue;
        const std::string key = trim(line.substr(0, equals));
        const std::string value = trim(line.substr(equals + 1));
        if (key == "JobCompType") type = value;
        if (key == "JobCompLoc") location = value;
      }
      if (type == "jobcomp/filetxt" && !location.empty()) jobcomp_file = fs::path(location);
    }
  }

  static std::optional<int> read_exit_code(const Launch& launch) {
    const auto text = read_small_file(launch.job_dir / kExitCodeFile);
    if (!text) return std::nullopt;
    try {
      return std::stoi(trim(*text));
    } catch (const std::exception&) {
      return std::nullopt;  // being written; the next scan reads it
    }
  }

  /// The exited event when the job is over, or nullopt while it is not (yet) known to be.
  std::optional<ExecutorEvent> check_exit(Launch& launch, std::vector<ExecutorEvent>& events) {
    const auto now = Clock::now();
    if (launch.dropped)
      return exited(launch, std::nullopt, SIGTERM, launch.dropped_reason + job_suffix(launch),
                    true);
    if (launch.submit_error)
      return exited(launch, std::nullopt, std::nullopt, "sbatch failed: " + *launch.submit_error,
                    launch.submit_error_transient);
    if (!launch.submitted) return std::nullopt;

    const auto exit_code = read_exit_code(launch);
    const bool slurm_done = is_terminal_slurm_state(launch.slurm_state) || launch.gone_from_queue;
    if (exit_code && (*exit_code == 0 || launch.in_allocation)) {
      // A clean finish needs no word from Slurm; nor does one job of a packed allocation (the
      // allocation goes on with the others).
    } else if (exit_code) {
      if (!launch.exit_file_seen) {
        launch.exit_file_seen = now;
        queue_refresh_wanted = true;
      }
      if (!slurm_done && now - *launch.exit_file_seen < kStateAfterExitFile) {
        queue_refresh_wanted = true;
        return std::nullopt;
      }
    } else {
      if (!slurm_done) return std::nullopt;
      if (!launch.finished_without_file) {
        launch.finished_without_file = now;
        return std::nullopt;
      }
      if (now - *launch.finished_without_file <
          std::chrono::duration<double>(settings.exit_file_grace_s))
        return std::nullopt;
    }
    if (launch.gone_from_queue && !is_terminal_slurm_state(launch.slurm_state))
      look_up_finished_state(launch);
    check_started(launch, events);
    read_lines(launch, true, events);
    return exit_code ? exited_with_status(launch, *exit_code) : exited_by_slurm(launch);
  }

  std::string job_suffix(const Launch& launch) const {
    return " [Slurm job " + launch.external_id + "]";
  }

  ExecutorEvent exited_with_status(const Launch& launch, int status) {
    const std::string& state = launch.slurm_state;
    const bool killed_by_slurm = state == "CANCELLED" || state == "TIMEOUT" ||
                                 state == "PREEMPTED" || state == "NODE_FAIL" ||
                                 state == "OUT_OF_MEMORY" || state == "BOOT_FAIL";
    std::optional<int> code = status;
    std::optional<int> signal;
    if (status > 128 && status < 160) {
      code.reset();
      signal = status - 128;
    }
    if (status == 0)
      return exited(launch, 0, std::nullopt, "worker finished" + job_suffix(launch), false);
    if (status == kExitCheckpointed) {
      std::string why;
      if (state == "CANCELLED" || state == "PREEMPTED")
        why = outcome_for_slurm_state(state, launch.time_limit).reason;
      else if (launch.terminate_requested)
        why = "terminated on request (scancel --signal=TERM)";
      else if (fs::exists(launch.job_dir / kSignalFile))
        // Not worded "timeout": the job did not time out, it stopped in time and resumes.
        why = "Slurm time limit " + launch.time_limit + " near: SIGTERM";
      else
        why = "worker stopped";
      return exited(launch, code, std::nullopt,
                    why + ", worker checkpointed (exit 75): resume" + job_suffix(launch), true);
    }
    if (killed_by_slurm) {
      const auto outcome = outcome_for_slurm_state(state, launch.time_limit);
      return exited(launch, code, signal,
                    outcome.reason + ", worker " +
                        (signal ? "killed by signal " + std::to_string(*signal)
                                : "exit status " + std::to_string(status)) +
                        job_suffix(launch),
                    outcome.transient);
    }
    return exited(launch, code, signal,
                  (signal ? "worker killed by signal " + std::to_string(*signal)
                          : "worker exited with status " + std::to_string(status)) +
                      " (see " + (launch.job_dir / kStderrFile).string() + ")" + job_suffix(launch),
                  false);
  }

  ExecutorEvent exited_by_slurm(const Launch& launch) {
    const auto outcome = outcome_for_slurm_state(launch.slurm_state, launch.time_limit);
    std::string reason = outcome.reason;
    if (!launch.started && launch.in_allocation) {
      return exited(
          launch, std::nullopt, std::nullopt,
          "not started: its packed allocation ended first (" + reason + ")" + job_suffix(launch),
          true);
    }
    if (!launch.started) reason += ", before the worker started";
    if (launch.slurm_state == "FAILED" || launch.slurm_state == "COMPLETED")
      reason += " (see the batch log slurm-*.log)";
    // Transient: no status at all (the scheduler's "lost", retried). Final: killed by Slurm.
    const std::optional<int> signal =
        outcome.transient ? std::nullopt : std::optional<int>(SIGKILL);
    return exited(launch, std::nullopt, signal, reason + job_suffix(launch), outcome.transient);
  }

  static ExecutorEvent exited(const Launch& launch, std::optional<int> code,
                              std::optional<int> signal, std::string reason, bool transient) {
    ExecutorEvent event;
    event.kind = ExecutorEvent::Kind::exited;
    event.id = launch.id;
    event.exit_code = code;
    event.signal = signal;
    event.reason = std::move(reason);
    event.transient = transient;
    event.external_id = launch.external_id;
    return event;
  }

  void scan(std::vector<ExecutorEvent>& events) {
    last_scan = Clock::now();
    const auto since_refresh = last_scan - last_queue_refresh;
    const bool refresh_due =
        (queue_refresh_wanted && since_refresh >= kMinQueueRefresh) ||
        since_refresh >= std::chrono::duration<double>(settings.poll_interval_s);
    bool any_submitted = false;
    for (const auto& [id, launch] : launches) any_submitted |= launch.submitted;
    if (refresh_due && any_submitted) refresh_queue();
    std::vector<LaunchId> finished;
    for (auto& [id, launch] : launches) {
      // Jobs Slurm last saw pending cannot have written anything: their files are looked at
      // again once a queue snapshot shows them started (at most poll_interval_s later).
      if (launch.slurm_state == "PENDING" && !launch.dropped) continue;
      if (launch.submitted) {
        check_started(launch, events);
        if (launch.started) read_lines(launch, false, events);
      }
      if (auto event = check_exit(launch, events)) {
        events.push_back(std::move(*event));
        finished.push_back(id);
      }
    }
    for (const auto id : finished) {
      const auto [first, last] = by_external_id.equal_range(launches.at(id).external_id);
      for (auto it = first; it != last; ++it) {
        if (it->second != id) continue;
        by_external_id.erase(it);
        break;
      }
      launches.erase(id);
    }
  }

  Launch& get(LaunchId id) {
    const auto found = launches.find(id);
    if (found == launches.end())
      throw std::invalid_argument("slurm executor: no active launch " + std::to_string(id));
    return found->second;
  }

  /// slurm.job_id's content as a Slurm id: "submitting NAME INDEX" (the orchestrator died
  /// while sbatch ran) is looked up by the unique job name in squeue, then the job completion
  /// log, then the started marker; "" when Slurm never accepted the job.
  std::string resolve_recorded_id(const fs::path& job_dir, const std::string& recorded) {
    std::istringstream fields(recorded);
    std::string mark, name;
    long index = -1;
    fields >> mark >> name >> index;
    if (mark != kSubmittingMark) return recorded;
    // Looking the name up while that sbatch still runs would miss the job it is about to get
    // accepted, and the job would be submitted a second time.
    if (sbatch_still_submitting(name)) {
      spdlog::info(
          "slurm: {} is still being submitted by an earlier orchestrator's sbatch; "
          "waiting for it",
          name);
      const auto give_up = Clock::now() + kOrphanSbatchWait;
      while (sbatch_still_submitting(name) && Clock::now() < give_up)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::string base;
    const std::vector<std::string> argv{
        settings.squeue, "-h", "-t", "all", "-u", user, "-n", name, "-o", "%A"};
    const auto result = run_command(argv);
    if (result.ok()) base = first_line(result.out);
    if (base.empty()) base = find_jobcomp_job_by_name(name);
    std::string resolved;
    if (!base.empty()) {
      resolved = index >= 0 ? base + "_" + std::to_string(index) : base;
    } else if (const auto started = read_small_file(job_dir / kStartedFile)) {
      std::istringstream marker(*started);
      marker >> resolved;
    }
    if (!resolved.empty()) util::write_file_atomically(job_dir / kJobIdFile, resolved + "\n");
    return resolved;
  }

  std::string find_jobcomp_job_by_name(const std::string& name) {
    resolve_jobcomp();
    if (!jobcomp_file) return "";
    std::ifstream in(*jobcomp_file);
    std::string line, found;
    while (std::getline(in, line)) {
      if (field_value(line, "Name") != name) continue;
      found = field_value(line, "ArrayJobId");
      if (found.empty()) found = field_value(line, "JobId");
    }
    return found;
  }

  /// A job of a packed allocation: withdrawn if nothing claimed it yet, else its worker gets
  /// SIGNAL through slurm.cancel (the other jobs of the allocation go on).
  static void stop_in_allocation(Launch& launch, const std::string& signal) {
    std::error_code error;
    if (fs::create_directory(launch.job_dir / kClaimDir, error)) {
      launch.dropped = true;
      launch.dropped_reason = "withdrawn from its packed allocation before it started";
      return;
    }
    util::write_file_atomically(launch.job_dir / kCancelFile, signal + "\n");
  }

  void scancel(const Launch& launch, const std::vector<std::string>& options) {
    std::vector<std::string> argv{settings.scancel};
    argv.insert(argv.end(), options.begin(), options.end());
    argv.push_back(launch.external_id);
    const auto result = run_command(argv);
    if (!result.ok()) spdlog::warn("slurm: {}", command_error(argv, result));
    queue_refresh_wanted = true;
  }
};

SlurmExecutor::SlurmExecutor(SlurmSettings settings)
    : impl_(std::make_unique<Impl>(std::move(settings))) {}

SlurmExecutor::~SlurmExecutor() = default;

int SlurmExecutor::capacity() const {
  return impl_->capacity_cores;
}

LaunchId SlurmExecutor::launch(const LaunchRequest& request) {
  auto& impl = *impl_;
  if (request.argv.empty())
    throw std::runtime_error("slurm executor: job " + request.job_id + ": empty argv");
  if (request.job_dir.string().find('\n') != std::string::npos)
    throw std::runtime_error("slurm executor: job " + request.job_id +
                             ": job directory name contains a newline");
  const fs::path job_dir = fs::absolute(request.job_dir);
  const int spec_ranks = std::max(1, request.ranks);
  Impl::Launch launch;
  launch.id = impl.next_id++;
  launch.job_id = request.job_id;
  launch.job_dir = job_dir;
  std::size_t class_index = 0;
  SlurmSizeClass size_class{0, "01:00:00", std::max(spec_ranks, request.cores), spec_ranks};
  if (!impl.settings.size_classes.empty()) {
    const auto& chosen = impl.settings.size_class_for(request.N);
    class_index = static_cast<std::size_t>(&chosen - impl.settings.size_classes.data());
    size_class = chosen;
  }
  // request.timeout is the scheduler's to enforce (its timeout is final; a Slurm time limit
  // means checkpoint and resume), so it does not shorten the class's limit.
  const auto limit = parse_slurm_time(size_class.time_limit);
  launch.time_limit = format_slurm_time(limit);
  launch.size_class = class_index;
  const int ranks = size_class.mpi_ranks;
  const int cores = std::max(size_class.cores, ranks);
  launch.packed = impl.settings.pack_max_seconds > 0 && ranks == 1 && cores == 1 &&
                  limit.count() <= impl.settings.pack_max_seconds;

  Impl::move_previous_attempt(job_dir);
  std::vector<std::string> command = impl.launcher_prefix(ranks, cores);
  command.insert(command.end(), request.argv.begin(), request.argv.end());
  Impl::write_wrapper(launch, command);

  const LaunchId id = launch.id;
  auto& stored = impl.launches.emplace(id, std::move(launch)).first->second;
  if (stored.packed) {
    auto& pack = impl.pending_packs[class_index];
    if (pack.ids.empty()) pack.since = Clock::now();
    pack.ids.push_back(id);
    return id;
  }
  try {
    impl.submit_single(stored, ranks, cores);
  } catch (...) {
    impl.launches.erase(id);
    throw;
  }
  return id;
}

std::vector<ExecutorEvent> SlurmExecutor::poll(std::chrono::milliseconds timeout) {
  auto& impl = *impl_;
  const auto deadline = Clock::now() + timeout;
  std::vector<ExecutorEvent> events;
  while (true) {
    impl.flush_packs();
    const auto since_scan = Clock::now() - impl.last_scan;
    if (since_scan >= kScanInterval) impl.scan(events);
    const auto now = Clock::now();
    if (!events.empty() || now >= deadline) return events;
    const auto next_scan = impl.last_scan + kScanInterval;
    std::this_thread::sleep_until(std::min(deadline, next_scan));
  }
}

void SlurmExecutor::terminate(LaunchId id) {
  auto& launch = impl_->get(id);
  launch.terminate_requested = true;
  if (!launch.submitted) {
    launch.dropped = true;
    return;
  }
  if (launch.in_allocation) {
    impl_->stop_in_allocation(launch, "TERM");
    return;
  }
  if (launch.started || launch.slurm_state == "RUNNING")
    impl_->scancel(launch, {"--batch", "--signal=TERM"});
  else
    impl_->scancel(launch, {});
}

void SlurmExecutor::kill(LaunchId id) {
  auto& launch = impl_->get(id);
  launch.kill_requested = true;
  if (!launch.submitted) {
    launch.dropped = true;
    return;
  }
  if (launch.in_allocation) {
    impl_->stop_in_allocation(launch, "KILL");
    return;
  }
  impl_->scancel(launch, {});
}

std::size_t SlurmExecutor::active() const {
  return impl_->launches.size();
}

Reattachment SlurmExecutor::reattach(const ReattachRequest& request) {
  Reattachment out;
  const auto id =
      adopt(request.job_id, request.external_id, request.job_dir, request.stdout_offset);
  if (!id) {
    out.kind = Reattachment::Kind::never_started;
    return out;
  }
  out.kind = Reattachment::Kind::attached;
  out.id = *id;
  out.description = "Slurm job " + external_id(*id);
  return out;
}

std::optional<LaunchId> SlurmExecutor::adopt(const std::string& job_id,
                                             const std::string& external_id,
                                             const fs::path& job_dir, std::uint64_t stdout_offset) {
  auto& impl = *impl_;
  const fs::path dir = fs::absolute(job_dir);
  std::string slurm_id = external_id;
  if (const auto recorded = read_small_file(dir / kJobIdFile)) {
    const std::string from_file = impl.resolve_recorded_id(dir, trim(*recorded));
    if (!from_file.empty() && from_file != slurm_id) {
      if (!slurm_id.empty())
        spdlog::warn(
            "slurm: job {}: the database says Slurm job {}, {} says {}; following the "
            "job directory",
            job_id, slurm_id, (dir / kJobIdFile).string(), from_file);
      slurm_id = from_file;
    }
  }
  if (slurm_id.empty()) return std::nullopt;
  const auto [first, last] = impl.by_external_id.equal_range(slurm_id);
  for (auto it = first; it != last; ++it)
    if (impl.launches.at(it->second).job_dir == dir) return it->second;
  Impl::Launch launch;
  launch.id = impl.next_id++;
  launch.job_id = job_id;
  launch.job_dir = dir;
  launch.external_id = slurm_id;
  launch.submitted = true;
  launch.submitted_at = Clock::time_point{};  // any later snapshot tells whether Slurm knows it
  launch.offset = stdout_offset;
  launch.time_limit = "unknown";
  // Jobs of a packed allocation share its id and have no batch script of their own.
  launch.in_allocation = slurm_id.find('_') == std::string::npos && !fs::exists(dir / kBatchFile);
  const LaunchId id = launch.id;
  impl.by_external_id.emplace(slurm_id, id);
  impl.launches.emplace(id, std::move(launch));
  impl.queue_refresh_wanted = true;
  return id;
}

std::string SlurmExecutor::external_id(LaunchId id) const {
  const auto found = impl_->launches.find(id);
  return found == impl_->launches.end() ? "" : found->second.external_id;
}

std::uint64_t SlurmExecutor::stdout_offset(LaunchId id) const {
  const auto found = impl_->launches.find(id);
  return found == impl_->launches.end() ? 0 : found->second.offset;
}

std::size_t SlurmExecutor::submissions() const {
  return impl_->submission_count;
}

std::unique_ptr<SlurmExecutor> make_slurm_executor(const SlurmSettings& settings) {
  return std::make_unique<SlurmExecutor>(settings);
}

}  // namespace rheo

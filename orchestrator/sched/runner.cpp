#include "rheo/reanalyze.hpp"
#include "rheo/runner.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "rheo/campaign.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/json_limits.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/result_check.hpp"
#include "rheo/scheduler.hpp"
#include "rheo/slurm_executor.hpp"
#include "rheo/store.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/util/search_path.hpp"
#include "rheo/util/substitute.hpp"

namespace rheo {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::atomic<int> g_signal{0};
std::atomic<int> g_signal_count{0};

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_signal_count.fetch_add(1);
}

/// Installs SIGINT/SIGTERM/SIGHUP handlers for the life of the object; ignores SIGPIPE. A hang-up
/// (the terminal or ssh session of `run` closed) stops like SIGTERM: workers checkpoint.
class SignalGuard {
 public:
  SignalGuard() {
    g_signal = 0;
    g_signal_count = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
    sigaction(SIGHUP, &sa, &old_hup_);
    struct sigaction ign {};
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    sigaction(SIGPIPE, &ign, &old_pipe_);
  }
  ~SignalGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
    sigaction(SIGHUP, &old_hup_, nullptr);
    sigaction(SIGPIPE, &old_pipe_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  struct sigaction old_int_ {
  }, old_term_{}, old_hup_{}, old_pipe_{};
};

std::string utc_now() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void append_line(const fs::path& file, const std::string& line) {
  std::ofstream out(file, std::ios::app);
  out << line << '\n';
}

std::string describe(const JobRow& row) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "P=%g N=%lld mu_ext=%g r=%d", row.P, static_cast<long long>(row.N),
                row.mu_ext, row.realization);
  return buf;
}

std::string format_duration(double seconds) {
  if (!(seconds >= 0) || seconds > 1e8) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[64];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", s / 3600, (s % 3600) / 60);
  } else if (s >= 60) {
    std::snprintf(buf, sizeof buf, "%lldm%02llds", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%llds", s);
  }
  return buf;
}

/// The pid recorded in lock file PATH, or "" if none can be read.
std::string lock_holder_pid(const fs::path& path) {
  std::ifstream in(path);
  std::string pid;
  if (!(in >> pid) || pid.find_first_not_of("0123456789") != std::string::npos) return "";
  return pid;
}

// --- leftover workers of a crashed orchestrator -------------------------------------------

/// argv of process PID, or empty if it is gone / unreadable.
std::vector<std::string> process_argv(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline", std::ios::binary);
  std::vector<std::string> argv;
  std::string arg;
  while (std::getline(in, arg, '\0')) argv.push_back(arg);
  return argv;
}

/// True unless PID is gone or a zombie.
bool process_running(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

/// Processes (not zombies) whose argv holds JOB_FILE as an argument: workers of that job.
std::vector<pid_t> workers_of(const std::set<std::string>& job_files,
                              std::map<pid_t, std::string>* which) {
  std::vector<pid_t> pids;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name));
    if (pid == ::getpid()) continue;
    const auto argv = process_argv(pid);
    for (std::size_t i = 1; i < argv.size(); ++i) {
      if (job_files.count(argv[i]) && process_running(pid)) {
        pids.push_back(pid);
        if (which) (*which)[pid] = argv[i];
        break;
      }
    }
  }
  return pids;
}

/// Parent of PID (0 if unknown).
pid_t parent_of(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return 0;
  const auto close = line.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream rest(line.substr(close + 1));
  std::string state;
  long ppid = 0;
  rest >> state >> ppid;
  return static_cast<pid_t>(ppid);
}

/// A live `rheosweep` (a process running this executable, not this process) that PID descends
/// from (through mpirun and the like): the orchestrator that owns the worker. 0 if none.
pid_t owning_orchestrator(pid_t pid) {
  struct stat self {};
  if (::stat("/proc/self/exe", &self) != 0) return 0;
  for (pid_t p = parent_of(pid), hops = 0; p > 1 && hops < 64; p = parent_of(p), ++hops) {
    if (p == ::getpid()) return 0;
    struct stat exe {};
    if (::stat(("/proc/" + std::to_string(p) + "/exe").c_str(), &exe) == 0 &&
        exe.st_dev == self.st_dev && exe.st_ino == self.st_ino && process_running(p)) {
      return p;
    }
  }
  return 0;
}

/// Kills every process running one of JOB_FILES (with its process group) and waits until they
/// are gone. Throws RunError if some survive 10 s, and before killing anything if one of them
/// belongs to a live orchestrator (a copy of the database, or a database reached by another
/// path, whose jobs are running): that worker is not a leftover.
void kill_leftover_workers(const std::set<std::string>& job_files) {
  if (job_files.empty()) return;
  std::map<pid_t, std::string> which;
  auto pids = workers_of(job_files, &which);
  for (pid_t pid : pids) {
    if (const pid_t owner = owning_orchestrator(pid)) {
      throw RunError("worker pid " + std::to_string(pid) + " of " + which[pid] +
                     " belongs to the running `rheosweep` pid " + std::to_string(owner) +
                     " (another database with the same job directories); not killed. Stop that "
                     "run first, or use a database of your own");
    }
  }
  for (pid_t pid : pids) {
    const pid_t group = ::getpgid(pid);
    spdlog::warn("killing leftover worker pid {} of {} (from an earlier run)", pid, which[pid]);
    if (group == pid) ::kill(-group, SIGKILL);
    ::kill(pid, SIGKILL);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!pids.empty()) {
    std::erase_if(pids, [](pid_t pid) { return !process_running(pid); });
    if (pids.empty()) break;
    if (std::chrono::steady_clock::now() > deadline) {
      throw RunError("leftover worker pid " + std::to_string(pids.front()) +
                     " does not die; stop it and run again");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

/// Bounds of protocol-garbage.log: per logged line, and per job and run.
constexpr std::size_t kMaxGarbageLineBytes = 4096;
constexpr std::size_t kMaxGarbageLogBytes = std::size_t{1} << 20;

/// Largest result.json read back from a job directory (real ones are a few kB).
constexpr std::size_t kMaxResultFileBytes = std::size_t{4} << 20;

/// The result a worker left in JOB_DIR/result.json, if it is a complete result for JOB_ID.
std::optional<json> leftover_result(const fs::path& job_dir, const std::string& job_id) {
  std::ifstream in(job_dir / "result.json", std::ios::binary);
  if (!in) return std::nullopt;
  // A result is a few kB; anything much larger, or nested deeper than any result, is not one.
  std::string text(kMaxResultFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxResultFileBytes || json_depth_exceeded_at(text)) {
    spdlog::warn(
        "{}: not a result (larger than {} bytes or nested deeper than {} levels); "
        "ignored",
        (job_dir / "result.json").string(), kMaxResultFileBytes, kMaxJsonDepth);
    return std::nullopt;
  }
  json doc = json::parse(text, nullptr, false);
  if (!doc.is_object()) return std::nullopt;
  if (!doc.contains("v")) doc["v"] = kProtocolVersion;
  if (!doc.contains("event")) doc["event"] = "result";
  DecodedLine decoded = decode_event_line(doc.dump());
  if (!decoded.event || decoded.event->type != EventType::result) return std::nullopt;
  if (event_text(decoded.event->body, "job_id", job_id) != job_id) return std::nullopt;
  return decoded.event->body;
}

// --- progress ------------------------------------------------------------------------------

class Progress {
 public:
  Progress(bool live, std::size_t total, double total_cost)
      : live_(live),
        total_(total),
        total_cost_(total_cost),
        started_(std::chrono::steady_clock::now()) {}

  void finished(double cost) {
    ++done_;
    done_cost_ += cost;
  }
  void failed(double cost) {
    ++failed_;
    done_cost_ += cost;
  }
  void set_running(std::size_t running) { running_ = running; }

  /// Call before writing a log line (clears the live line).
  void clear() {
    if (live_ && shown_) {
      std::fputs("\r\033[K", stderr);
      shown_ = false;
    }
  }
  /// Redraws the live line (at most every 200 ms unless FORCE).
  void draw(bool force = false) {
    if (!live_) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force && shown_ && now - last_draw_ < std::chrono::milliseconds(200)) return;
    last_draw_ = now;
    std::fprintf(stderr, "\r\033[K%s", line().c_str());
    std::fflush(stderr);
    shown_ = true;
  }
  void finish_line() {
    if (live_ && shown_) {
      std::fputc('\n', stderr);
      shown_ = false;
    }
  }
  /// In a log (no live line): " [done ... | ETA ...]" to append to a job's line.
  std::string plain_suffix() const { return live_ ? "" : " [" + line() + "]"; }
  std::string line() const {
    const std::size_t left = total_ - done_ - failed_;
    std::string eta = "?";
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    if (done_cost_ > 0 && total_cost_ > done_cost_) {
      eta = format_duration(elapsed * (total_cost_ - done_cost_) / done_cost_);
    } else if (left == 0) {
      eta = "0s";
    }
    char buf[200];
    std::snprintf(buf, sizeof buf, "done %zu | running %zu | failed %zu | left %zu | ETA %s", done_,
                  running_, failed_, left, eta.c_str());
    return buf;
  }

 private:
  bool live_;
  std::size_t total_, done_ = 0, failed_ = 0, running_ = 0;
  double total_cost_, done_cost_ = 0;
  std::chrono::steady_clock::time_point started_, last_draw_{};
  bool shown_ = false;
};

/// What a result of job JOB_ID (row ROW, directory DIR) is checked against.
ResultExpectation expectation(const std::string& job_id, const fs::path& dir, const JobRow& row) {
  ResultExpectation e{job_id, dir, std::nullopt};
  const json* interval = nullptr;
  if (row.spec.is_object() && row.spec.contains("run") && row.spec["run"].is_object() &&
      row.spec["run"].contains("sample_interval")) {
    interval = &row.spec["run"]["sample_interval"];
  }
  if (interval && interval->is_number_integer()) e.sample_interval = interval->get<std::int64_t>();
  if (!e.sample_interval) e.sample_interval = RunParams{}.sample_interval;
  return e;
}

// --- the sink: every state change goes to the Store ------------------------------------------

class StoreSink final : public SchedulerSink {
 public:
  StoreSink(Store& store, std::string executor_name, std::map<std::string, JobRow> rows,
            Progress& progress)
      : store_(store),
        executor_(std::move(executor_name)),
        rows_(std::move(rows)),
        progress_(progress) {}

  void on_launching(const ScheduledJob& job, int attempt, bool resume) override {
    std::error_code ec;
    fs::remove(job.job_dir / "result.json", ec);  // a result.json present later is this attempt's
    append_line(job.job_dir / "worker.stderr", "--- rheosweep: attempt " + std::to_string(attempt) +
                                                   (resume ? " (resume)" : "") + " at " +
                                                   utc_now() + " ---");
    attempt_ids_[job.job_id] = store_.begin_attempt(job.job_id, executor_, "", 0, "");
  }

  void on_started(const ScheduledJob& job, const ExecutorEvent& started) override {
    store_.update_attempt_launch(attempt_ids_.at(job.job_id), started.host, started.pid,
                                 started.external_id);
  }

  void on_event(const ScheduledJob& job, const ParsedEvent& event) override {
    const std::int64_t attempt = attempt_ids_.at(job.job_id);
    switch (event.type) {
      case EventType::hello:
        store_.record_worker_hello(attempt, event_text(event.body, "worker", ""),
                                   event_text(event.body, "lammps_version", ""));
        break;
      case EventType::checkpoint:
        if (event.body["step"].is_number()) {
          store_.record_checkpoint(attempt, event.body["step"].get<std::int64_t>());
        }
        break;
      case EventType::error:
        progress_.clear();
        spdlog::warn("job {} ({}): worker error ({}): {}", job.job_id, describe(row(job)),
                     event_text(event.body, "kind", "?"), event_text(event.body, "message", ""));
        break;
      case EventType::progress:
      case EventType::result:
        break;
    }
  }

  void on_garbage(const ScheduledJob& job, const std::string& line,
                  const std::string& why) override {
    // Bounded: each line at most kMaxGarbageLineBytes, at most kMaxGarbageLogBytes per job and
    // run; a worker printing without end cannot fill the disk.
    std::size_t& logged = garbage_bytes_[job.job_id];
    if (logged < kMaxGarbageLogBytes) {
      std::string entry = utc_now() + " " + why + ": ";
      if (line.size() > kMaxGarbageLineBytes) {
        entry += line.substr(0, kMaxGarbageLineBytes) + "... (" + std::to_string(line.size()) +
                 " bytes, the rest not logged)";
      } else {
        entry += line;
      }
      logged += entry.size() + 1;
      if (logged >= kMaxGarbageLogBytes) {
        entry += "\n" + utc_now() + " rheosweep: " + std::to_string(kMaxGarbageLogBytes) +
                 " bytes logged for this job in this run; further lines that are not events are "
                 "dropped";
      }
      append_line(job.job_dir / "protocol-garbage.log", entry);
    }
    if (warned_garbage_.insert(job.job_id).second) {
      progress_.clear();
      spdlog::warn("job {}: worker printed a line that is not a protocol event ({}); kept in {}",
                   job.job_id, why, (job.job_dir / "protocol-garbage.log").string());
    }
  }

  void on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) override {
    const std::int64_t attempt = attempt_ids_.at(job.job_id);
    attempt_ids_.erase(job.job_id);
    const JobRow& r = row(job);
    progress_.clear();
    if (end.disposition == JobDisposition::finished) {
      if (auto problem = result_problem(*end.result, expectation(job.job_id, job.job_dir, r))) {
        reject_result(attempt, job.job_id, job.job_dir, end.exit_code, *problem);
        progress_.failed(r.cost);
        ++failed_;
        return;
      }
      const std::string status = event_text(*end.result, "status", "");
      if (status == "failed") {
        const std::string reason = event_text(*end.result, "reason", "worker reported failure");
        store_.end_attempt(attempt, end.exit_code, "failed", reason, JobStatus::failed);
        progress_.failed(r.cost);
        ++failed_;
        spdlog::error("job {} ({}) failed: {}", job.job_id, describe(r), reason);
        return;
      }
      try {
        // A busy or full database may recover: retry with backoff (0.25, 0.5, 1 s) before
        // giving up on recording (the result stays in result.json either way).
        for (int retry = 0;; ++retry) {
          try {
            store_.record_result(attempt, job.job_id, *end.result,
                                 event_text(*end.result, "series_file", "series.csv"));
            break;
          } catch (const StoreError& e) {
            if (retry == 3) throw;
            spdlog::warn("job {}: recording its result failed ({}); retrying", job.job_id,
                         e.what());
            std::this_thread::sleep_for(std::chrono::milliseconds(250) * (1 << retry));
          }
        }
        if (end.exit_code) store_.set_attempt_exit_code(attempt, *end.exit_code);
      } catch (const StoreError& e) {
        const std::string message = std::string("result could not be recorded: ") + e.what() +
                                    "; kept in result.json, the next run records it";
        store_.end_attempt(attempt, end.exit_code, "failed", message, JobStatus::failed);
        progress_.failed(r.cost);
        ++failed_;
        spdlog::error("job {} ({}): {}", job.job_id, describe(r), message);
        return;
      }
      progress_.finished(r.cost);
      spdlog::info("job {} ({}) {} after {} steps{}", job.job_id, describe(r), status,
                   event_text(*end.result, "steps", "?"), progress_.plain_suffix());
      return;
    }
    const std::string outcome = to_string(end.outcome);
    switch (end.disposition) {
      case JobDisposition::failed:
        store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::failed);
        progress_.failed(r.cost);
        ++failed_;
        spdlog::error("job {} ({}) failed: {}{}", job.job_id, describe(r), end.message,
                      progress_.plain_suffix());
        break;
      case JobDisposition::retry:
        store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::pending);
        spdlog::warn("job {} ({}): {}; retrying in {:.1f} s{}", job.job_id, describe(r),
                     end.message, static_cast<double>(end.retry_delay.count()) / 1000.0,
                     end.resume_next ? " from its checkpoint" : "");
        break;
      case JobDisposition::stopped:
        store_.end_attempt(attempt, end.exit_code, outcome, end.message, JobStatus::pending);
        spdlog::info("job {} ({}): {}", job.job_id, describe(r), end.message);
        break;
      case JobDisposition::finished:
        break;
    }
  }

  /// An attempt recorded by an earlier orchestrator whose worker was re-attached.
  void adopt(const std::string& job_id, std::int64_t attempt_id) {
    attempt_ids_[job_id] = attempt_id;
  }

  std::size_t failed() const { return failed_; }

 private:
  const JobRow& row(const ScheduledJob& job) const { return rows_.at(job.job_id); }

  /// Ends ATTEMPT as failed because its result is not one (nothing of it is recorded) and
  /// keeps the worker's result.json as result.json.rejected for inspection.
  void reject_result(std::int64_t attempt, const std::string& job_id, const fs::path& job_dir,
                     std::optional<int> exit_code, const std::string& problem) {
    const std::string message = "invalid result: " + problem;
    store_.end_attempt(attempt, exit_code, "invalid_result", message, JobStatus::failed);
    std::error_code ec;
    if (fs::exists(job_dir / "result.json", ec)) {
      fs::rename(job_dir / "result.json", job_dir / "result.json.rejected", ec);
    }
    spdlog::error("job {}: {}; nothing of it was recorded{}", job_id, message,
                  progress_.plain_suffix());
  }

  Store& store_;
  std::string executor_;
  std::map<std::string, JobRow> rows_;
  Progress& progress_;
  std::map<std::string, std::int64_t> attempt_ids_;
  std::set<std::string> warned_garbage_;
  std::map<std::string, std::size_t> garbage_bytes_;  ///< logged per job in this run
  std::size_t failed_ = 0;
};

struct Backend {
  std::unique_ptr<Executor> executor;
  std::optional<SlurmSettings> settings;  ///< Slurm only
  bool slurm() const { return settings.has_value(); }
};

Backend make_backend(const RunOptions& options, const Campaign& campaign, int cores) {
  Backend b;
  if (options.backend == kLocalExecutorName) {
    b.executor = std::make_unique<LocalExecutor>(cores);
  } else if (options.backend == "slurm") {
    b.settings = campaign.settings.slurm;
    if (options.cores > 0) b.settings->max_queued_cores = options.cores;
    b.executor = make_slurm_executor(*b.settings);
  } else {
    throw RunError("unknown backend '" + options.backend + "' (expected local or slurm)");
  }
  return b;
}

/// Attempts the executor re-attached (their workers run on): the result maps their job ids to
/// the executor's launch id and the attempt id.
struct Adopted {
  LaunchId launch = 0;
  std::int64_t attempt_id = 0;
};

/// Ends the attempts a crashed orchestrator left open. An attempt of this run's executor is
/// re-attached when the executor can (Executor::reattach). Local workers are killed; a result
/// such a worker completed meanwhile (result.json) is recorded instead of recomputed. An
/// attempt of another executor that re-attaches makes the run refuse to start (no job may
/// run twice).
std::map<std::string, Adopted> recover(Store& store, Executor& executor,
                                       const std::string& executor_name) {
  std::map<std::string, Adopted> adopted;
  const auto open = store.open_attempts();
  if (open.empty()) return adopted;
  std::set<std::string> job_files;
  std::map<std::int64_t, fs::path> dirs;
  std::vector<AttemptRow> local;
  for (const auto& a : open) {
    auto row = store.job(a.job_id);
    if (!row) continue;
    dirs[a.attempt_id] = row->job_dir;
    if (a.executor == executor_name) {
      const Reattachment r = executor.reattach({a.job_id, row->job_dir, a.external_id, 0});
      if (r.kind == Reattachment::Kind::attached) {
        adopted[a.job_id] = Adopted{r.id, a.attempt_id};
        spdlog::info("job {}: re-attached to {}", a.job_id, r.description);
        continue;
      }
      if (r.kind == Reattachment::Kind::never_started) {
        store.abandon_attempt(a.attempt_id, "orchestrator stopped before the " + executor_name +
                                                " executor accepted attempt " +
                                                std::to_string(a.attempt_id));
        continue;
      }
    } else if (a.executor != kLocalExecutorName) {
      throw RunError("attempt " + std::to_string(a.attempt_id) + " of job " + a.job_id +
                     " runs under " + a.executor + " (job " +
                     (a.external_id.empty() ? std::string("?") : a.external_id) +
                     "); run with --backend " + a.executor + " to re-attach it");
    }
    local.push_back(a);
    job_files.insert((fs::path(row->job_dir) / "JOB.json").string());
  }
  kill_leftover_workers(job_files);
  for (const auto& a : local) {
    const fs::path dir = dirs[a.attempt_id];
    std::optional<json> result = leftover_result(dir, a.job_id);
    if (result) {
      const auto row = store.job(a.job_id);
      if (auto problem = result_problem(*result, expectation(a.job_id, dir, *row))) {
        spdlog::warn(
            "job {}: leftover result.json is not a result ({}); kept as "
            "result.json.rejected, the job runs again",
            a.job_id, *problem);
        std::error_code ec;
        fs::rename(dir / "result.json", dir / "result.json.rejected", ec);
        result.reset();
      }
    }
    if (result) {
      const std::string status = event_text(*result, "status", "");
      try {
        if (status == "failed") {
          store.end_attempt(a.attempt_id, std::nullopt, "failed",
                            event_text(*result, "reason", "worker reported failure"),
                            JobStatus::failed);
        } else {
          store.record_result(a.attempt_id, a.job_id, *result,
                              event_text(*result, "series_file", "series.csv"));
        }
        spdlog::info("job {}: recorded the result its worker wrote while no orchestrator ran",
                     a.job_id);
        continue;
      } catch (const StoreError& e) {
        spdlog::warn("job {}: leftover result.json not usable ({}); the job runs again", a.job_id,
                     e.what());
      }
    }
    const std::string reason = "orchestrator stopped while attempt " +
                               std::to_string(a.attempt_id) + " ran (pid " + std::to_string(a.pid) +
                               " on " + (a.host.empty() ? std::string("?") : a.host) +
                               "); worker stopped";
    store.abandon_attempt(a.attempt_id, reason);
    spdlog::info("job {}: {}; it resumes from its last checkpoint", a.job_id, reason);
  }
  return adopted;
}

/// A job that is to run but whose worker already finished: a valid result.json in DIR that
/// was never recorded (the store failed while recording it, or the database was restored from
/// a backup). Records it under a new attempt and returns true; the job is not computed again.
/// A result.json that is not a valid result is left for the next attempt to replace.
bool record_kept_result(Store& store, const std::string& executor, const JobRow& row,
                        const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / "result.json", ec)) return false;
  const auto result = leftover_result(dir, row.job_id);
  if (!result || event_text(*result, "status", "") == "failed") return false;
  if (result_problem(*result, expectation(row.job_id, dir, row))) return false;
  const std::int64_t attempt = store.begin_attempt(row.job_id, executor, "", 0, "");
  try {
    store.record_result(attempt, row.job_id, *result,
                        event_text(*result, "series_file", "series.csv"));
  } catch (const StoreError& e) {
    store.end_attempt(attempt, std::nullopt, "crashed",
                      std::string("kept result.json could not be recorded: ") + e.what(),
                      JobStatus::pending);
    return false;
  }
  spdlog::info(
      "job {} ({}): recorded the result.json its worker wrote earlier (not recorded "
      "then); not computed again",
      row.job_id, describe(row));
  return true;
}

/// The launcher prefix for a local MPI job of RANKS ranks.
std::vector<std::string> mpi_launcher(const RunOptions& options, int ranks) {
  std::vector<std::string> argv =
      util::substitute_all(options.mpi_launcher, {{"{ranks}", std::to_string(ranks)}});
  if (argv.empty()) return argv;
  const auto exe = util::find_on_path(argv.front());
  if (!exe) {
    throw RunError("a job wants " + std::to_string(ranks) + " MPI ranks but " + argv.front() +
                   " is not on PATH");
  }
  argv.front() = exe->string();
  // Open MPI refuses to run as root unless told; workers of a root orchestrator are root.
  if (::geteuid() == 0) {
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
    ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
  }
  return argv;
}

}  // namespace

RunControls run_controls(const RunOptions& options, const LocalSettings& campaign_local) {
  RunControls controls;
  if (campaign_local.max_attempts) controls.max_attempts = *campaign_local.max_attempts;
  if (options.max_attempts) controls.max_attempts = *options.max_attempts;
  controls.timeout = options.timeout ? options.timeout : campaign_local.job_timeout;
  if (campaign_local.retry_backoff) controls.backoff_initial = *campaign_local.retry_backoff;
  if (options.backoff_initial) controls.backoff_initial = *options.backoff_initial;
  return controls;
}

fs::path jobs_root_for(const fs::path& db) {
  return fs::path(db.string() + ".jobs");
}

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

fs::path find_worker(const std::optional<fs::path>& explicit_path) {
  const auto executable = util::is_executable_file;
  std::vector<std::string> tried;
  if (explicit_path) {
    if (executable(*explicit_path)) return fs::absolute(*explicit_path);
    throw RunError("--worker " + explicit_path->string() + ": not an executable file");
  }
  if (const char* env = std::getenv("RHEOSWEEP_WORKER"); env && *env) {
    if (executable(env)) return fs::absolute(env);
    throw RunError(std::string("RHEOSWEEP_WORKER=") + env + ": not an executable file");
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path sibling = self.parent_path() / "rheosweep-worker";
    if (executable(sibling)) return sibling;
    tried.push_back(sibling.string());
  }
#ifdef RHEO_BUILD_TREE_WORKER
  if (const fs::path built(RHEO_BUILD_TREE_WORKER); executable(built)) return built;
  tried.emplace_back(RHEO_BUILD_TREE_WORKER);
#endif
  if (const char* path = std::getenv("PATH")) {
    if (auto found = util::find_executable("rheosweep-worker", path)) return *found;
    tried.emplace_back("PATH");
  }
  std::string list;
  for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw RunError("cannot find rheosweep-worker (tried --worker, $RHEOSWEEP_WORKER, " + list + ")");
}

int run_campaign(const RunOptions& options) {
  const Campaign campaign = load_campaign(options.campaign_file);
  if (options.worker_command.empty()) throw RunError("no worker command");
  const int cores = options.cores > 0 ? options.cores : hardware_cores();

  WriterLock lock(options.db);
  auto store = Store::open(options.db, Store::Mode::read_write);
  if (const int stale = store->stale_result_count(kAnalysisVersion); stale > 0) {
    const ReanalysisSummary re = reanalyze(*store, std::nullopt, true);
    spdlog::info("reanalyzed {} result{} of an older analysis from their stored series ({} "
                 "changed classification)",
                 re.results, re.results == 1 ? "" : "s", re.status_changed);
  }
  const fs::path jobs_root = fs::absolute(jobs_root_for(options.db));
  fs::create_directories(jobs_root);

  Backend backend = make_backend(options, campaign, cores);
  SignalGuard signals;
  const auto adopted = recover(*store, *backend.executor, options.backend);
  const std::int64_t campaign_id = store->sync_campaign(campaign, jobs_root);
  const auto runnable = store->runnable_jobs(campaign_id);

  std::size_t finished_before = 0;
  for (const auto& entry : store->plan(campaign)) {
    if (entry.kind == PlanEntry::Kind::finished) ++finished_before;
  }

  const bool live =
      options.progress == RunOptions::Progress::live ||
      (options.progress == RunOptions::Progress::automatic && ::isatty(STDERR_FILENO));
  double total_cost = 0;
  for (const auto& r : runnable) total_cost += r.cost;
  Progress progress(live, runnable.size(), total_cost);

  const int capacity = backend.executor->capacity();
  spdlog::info("campaign {}: {} jobs, {} finished earlier, {} to run on {} core{} ({}), db {}",
               campaign.name, campaign.jobs.size(), finished_before, runnable.size(), capacity,
               capacity == 1 ? "" : "s", options.backend, options.db.string());

  const RunControls controls =
      run_controls(options, backend.slurm() ? LocalSettings{} : campaign.settings.local);
  SchedulerOptions sched;
  sched.worker_command = options.worker_command;
  sched.max_attempts = controls.max_attempts;
  sched.timeout = controls.timeout;
  sched.kill_grace = options.kill_grace;
  sched.backoff_initial = controls.backoff_initial;
  sched.enforce_timeout = !backend.slurm();  // it would count queue time
  if (backend.slurm() && options.timeout) {
    spdlog::warn(
        "--timeout is not used with --backend slurm: each size class's time_limit "
        "applies (docs/slurm.md)");
  }

  std::map<std::string, JobRow> rows;
  std::vector<ScheduledJob> jobs;
  std::size_t setup_failed = 0;
  std::size_t relocated = 0;
  for (const auto& r : runnable) {
    // The recorded job directory while it exists. One that is gone while DB.jobs/<job_id>
    // beside the database exists means the sweep folder was moved (`mv`): the job continues
    // there, from the checkpoints found there, instead of from scratch at the old path.
    fs::path dir = r.job_dir.empty() ? jobs_root / r.job_id : fs::path(r.job_dir);
    std::error_code exists_ec;
    if (!adopted.count(r.job_id) && dir != jobs_root / r.job_id && !fs::exists(dir, exists_ec) &&
        fs::is_directory(jobs_root / r.job_id, exists_ec)) {
      dir = jobs_root / r.job_id;
      store->set_job_dir(r.job_id, dir);
      ++relocated;
    }
    if (!adopted.count(r.job_id) && record_kept_result(*store, options.backend, r, dir)) {
      progress.finished(r.cost);
      continue;
    }
    JobSpec spec;
    try {
      fs::create_directories(dir);
      json doc = r.spec;
      doc["job_id"] = r.job_id;
      doc["job_dir"] = dir.string();
      spec = job_spec_from_json(doc);  // refuses a spec the worker would refuse
      if (!adopted.count(r.job_id)) {
        util::write_file_atomically(dir / "JOB.json", to_json(spec).dump(2) + "\n");
      }
    } catch (const std::exception& e) {
      // One job directory that cannot be made or written fails that job, not the run.
      const std::string message = "job directory " + dir.string() + ": " + e.what();
      const std::int64_t attempt = store->begin_attempt(r.job_id, options.backend, "", 0, "");
      store->end_attempt(attempt, std::nullopt, "launch_failed", message, JobStatus::failed);
      progress.failed(r.cost);
      ++setup_failed;
      spdlog::error("job {} ({}) failed: {}", r.job_id, describe(r), message);
      continue;
    }
    int job_cores = std::max(1, spec.mpi_ranks);
    if (backend.settings && !backend.settings->size_classes.empty()) {
      job_cores = std::max(1, backend.settings->size_class_for(spec.N).cores);
    }
    ScheduledJob job{r.job_id, dir, job_cores, r.cost, r.has_checkpoint, {}};
    job.N = spec.N;
    job.ranks = spec.mpi_ranks;
    if (!backend.slurm() && spec.mpi_ranks > 1) {
      job.launcher = mpi_launcher(options, spec.mpi_ranks);
    }
    jobs.push_back(std::move(job));
    rows.emplace(r.job_id, r);
  }

  if (relocated > 0) {
    spdlog::info(
        "{} job director{} no longer at the recorded path, continued under {} (the "
        "sweep folder was moved)",
        relocated, relocated == 1 ? "y" : "ies", jobs_root.string());
  }
  StoreSink sink(*store, options.backend, rows, progress);
  SteadyClock clock;
  Scheduler scheduler(*backend.executor, sink, clock, sched);
  for (auto& j : jobs) {
    if (auto it = adopted.find(j.job_id); it != adopted.end()) {
      sink.adopt(j.job_id, it->second.attempt_id);
      scheduler.adopt(std::move(j), it->second.launch);
    } else {
      scheduler.add(std::move(j));
    }
  }

  int handled_signals = 0;
  try {
    for (;;) {
      const int signals_now = g_signal_count.load();
      while (handled_signals < signals_now) {
        ++handled_signals;
        progress.clear();
        if (handled_signals == 1) {
          spdlog::warn("{}: stopping; workers checkpoint and exit (again to kill them)",
                       g_signal.load() == SIGINT   ? "SIGINT"
                       : g_signal.load() == SIGHUP ? "SIGHUP"
                                                   : "SIGTERM");
        } else {
          spdlog::warn("killing the workers");
        }
        scheduler.stop();
      }
      if (!scheduler.step()) break;
      progress.set_running(scheduler.counts().running);
      progress.draw();
    }
  } catch (const std::exception& e) {
    // A broken store (locked past the busy timeout, disk full): stop gracefully. Every worker
    // gets SIGTERM and --kill-grace to checkpoint and exit; only then does the executor's
    // destructor kill what remains. Their attempts stay open in the database, and the next
    // `run` finds them (recovery) and resumes from the checkpoints.
    progress.clear();
    spdlog::error("{}", e.what());
    const std::size_t running = backend.executor->active();
    if (running > 0) {
      spdlog::error(
          "stopping: {} worker{} checkpoint and exit (at most {:.0f} s); run the same "
          "command again to resume",
          running, running == 1 ? "" : "s",
          std::chrono::duration<double>(options.kill_grace).count());
    }
    scheduler.stop();
    const auto deadline = std::chrono::steady_clock::now() + options.kill_grace;
    while (backend.executor->active() > 0 && std::chrono::steady_clock::now() < deadline) {
      backend.executor->poll(std::chrono::milliseconds(100));  // events are dropped: no store
    }
    throw RunError(std::string("stopped because the database failed: ") + e.what() +
                   "; nothing finished was lost, run the same command again to resume");
  }
  progress.set_running(0);
  progress.draw(true);
  progress.finish_line();

  const auto counts = scheduler.counts();
  const int sig = g_signal.load();
  if (sig != 0) {
    spdlog::warn("stopped: {} finished, {} failed, {} left for the next run", counts.finished,
                 counts.failed, counts.stopped);
    return 128 + sig;
  }
  const std::size_t failed = sink.failed() + setup_failed;
  spdlog::info("campaign {}: {} finished, {} failed in this run", campaign.name,
               counts.finished + counts.failed - sink.failed(), failed);
  return failed > 0 ? 1 : 0;
}

}  // namespace rheo

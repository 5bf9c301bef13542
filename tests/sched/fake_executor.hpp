#pragma once
// A simulated Executor for scheduler tests: no processes, no sleeps. Time is a ManualClock that
// poll() advances to the next scripted event (or by the whole timeout when none is due), so a
// test of hours of backoff and timeouts runs in microseconds.
#include <algorithm>
#include <csignal>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rheo/executor.hpp"
#include "rheo/protocol.hpp"
#include "rheo/scheduler.hpp"

namespace rheo::testing {

class ManualClock final : public Clock {
 public:
  time_point now() const override { return now_; }
  void advance(std::chrono::milliseconds d) { now_ += d; }
  void set(time_point t) { now_ = t; }

 private:
  time_point now_{std::chrono::hours(1000)};
};

/// What a simulated worker does, decided at launch.
struct Script {
  std::chrono::milliseconds duration{1000};  ///< time from start to exit
  std::vector<std::string> lines;            ///< emitted right after start
  /// Emitted `closing_lead` before the exit (at the exit's time when 0, in the same poll):
  /// a worker's result comes last, with only its exit after it.
  std::vector<std::string> closing_lines;
  std::chrono::milliseconds closing_lead{0};
  std::optional<int> exit_code = 0;
  std::optional<int> signal;
  bool hang = false;               ///< never exits by itself
  bool checkpoint_on_term = true;  ///< SIGTERM: emits a checkpoint and exits 75 after 10 ms
  bool transient = false;          ///< executor flags the exit transient (e.g. lost node)
  ExitCause cause = ExitCause::worker;
  std::string reason;
};

inline std::string result_line(const std::string& job_id, const std::string& status = "done") {
  return encode_event(EventType::result, {{"job_id", job_id},
                                          {"status", status},
                                          {"steps", 1000},
                                          {"converged", true},
                                          {"stats", nlohmann::json::object()},
                                          {"series_file", "series.csv"}});
}
/// A worker's hello; START_GATE: it says it takes --start-gate (the scheduler may prestart).
inline std::string hello_line(bool start_gate = true) {
  return encode_event(EventType::hello, {{"protocol", kProtocolVersion},
                                         {"worker", "fake"},
                                         {"lammps_version", "none"},
                                         {"job_id", "x"},
                                         {"pid", 1},
                                         {"resumed", false},
                                         {"start_gate", start_gate}});
}
inline std::string error_line(const std::string& kind, const std::string& message) {
  return encode_event(EventType::error, {{"kind", kind}, {"message", message}});
}
inline std::string checkpoint_line(std::int64_t step) {
  return encode_event(EventType::checkpoint, {{"step", step}, {"file", "restart.bin"}});
}

inline ExecutorEvent make_event(ExecutorEvent::Kind kind, LaunchId id) {
  ExecutorEvent e;
  e.kind = kind;
  e.id = id;
  return e;
}

class FakeExecutor final : public Executor {
 public:
  using Behaviour = std::function<Script(const LaunchRequest&, int launch_index_of_job)>;

  FakeExecutor(ManualClock& clock, int capacity, Behaviour behaviour)
      : clock_(clock), capacity_(capacity), behaviour_(std::move(behaviour)) {}

  int capacity() const override { return capacity_; }

  LaunchId launch(const LaunchRequest& request) override {
    if (fail_launch_for.count(request.job_id) && fail_launch_for[request.job_id]-- > 0) {
      throw std::runtime_error("fake launch failure");
    }
    if (request.gated && !gated_launches) throw std::logic_error("gated launch not supported");
    const int index = ++launch_counts[request.job_id];
    Script script = behaviour_(request, index);
    const LaunchId id = next_id_++;
    launches.push_back({id, request, clock_.now()});
    Proc proc;
    proc.request = request;
    proc.cores = request.cores;
    proc.script = script;
    const auto t = clock_.now();
    ExecutorEvent started = make_event(ExecutorEvent::Kind::started, id);
    started.pid = static_cast<std::int64_t>(1000 + id);
    started.host = "fakehost";
    proc.pending.emplace_back(t, started);
    if (request.gated) {
      proc.gated = true;
      if (die_at_gate.count(request.job_id) && die_at_gate[request.job_id]-- > 0) {
        ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
        exited.signal = SIGABRT;
        proc.pending.emplace_back(t + std::chrono::milliseconds(5), exited);
      }
    } else {
      run(proc, id);
    }
    procs_.emplace(id, std::move(proc));
    return id;
  }

  bool supports_gated_launch() const override { return gated_launches; }

  bool release(LaunchId id) override {
    released.push_back(id);
    auto it = procs_.find(id);
    if (it == procs_.end() || !it->second.gated || it->second.gate_closed) return false;
    const std::string& job_id = it->second.request.job_id;
    if (fail_release_for.count(job_id) && fail_release_for[job_id]-- > 0) {
      cancel(id);
      return false;
    }
    it->second.gated = false;
    run(it->second, id);
    return true;
  }

  void cancel(LaunchId id) override {
    cancelled.push_back(id);
    auto it = procs_.find(id);
    if (it == procs_.end() || !it->second.gated || it->second.gate_closed) return;
    it->second.gate_closed = true;
    drop_exit(it->second);
    ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
    exited.exit_code = kExitNotStarted;
    it->second.pending.emplace_back(clock_.now(), exited);
  }

  std::vector<ExecutorEvent> poll(std::chrono::milliseconds timeout) override {
    ++polls;
    total_wait += timeout;
    std::optional<Clock::time_point> next;
    for (const auto& [id, p] : procs_) {
      for (const auto& [t, e] : p.pending) next = next ? std::min(*next, t) : t;
    }
    const auto limit = clock_.now() + timeout;
    if (!next || *next > limit) {
      clock_.set(limit);
      return {};
    }
    if (*next > clock_.now()) clock_.set(*next);
    std::vector<ExecutorEvent> out;
    for (auto it = procs_.begin(); it != procs_.end();) {
      auto& pending = it->second.pending;
      bool exited = false;
      // Deliver this process's due events in order; stop at its first later one.
      while (!pending.empty() && pending.front().first <= clock_.now()) {
        exited = pending.front().second.kind == ExecutorEvent::Kind::exited;
        out.push_back(pending.front().second);
        pending.erase(pending.begin());
        if (exited) break;
      }
      if (exited) {
        if (it->second.counted) in_use_ -= it->second.cores;
        it = procs_.erase(it);
      } else {
        ++it;
      }
    }
    return out;
  }

  void terminate(LaunchId id) override {
    terminated.push_back(id);
    auto it = procs_.find(id);
    if (it == procs_.end()) return;
    Proc& p = it->second;
    if (p.gated) {  // held at its gate: SIGTERM's default action
      drop_exit(p);
      ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
      exited.signal = SIGTERM;
      p.pending.emplace_back(clock_.now(), exited);
      return;
    }
    if (!p.script.checkpoint_on_term) return;
    // It checkpoints and exits instead of printing what it would have printed later.
    std::erase_if(p.pending, [&](const auto& te) { return te.first > clock_.now(); });
    drop_exit(p);
    ExecutorEvent line = make_event(ExecutorEvent::Kind::line, id);
    line.text = checkpoint_line(500);
    const auto t = clock_.now() + std::chrono::milliseconds(10);
    p.pending.emplace_back(t, line);
    ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
    exited.exit_code = kExitCheckpointed;
    p.pending.emplace_back(t, exited);
  }

  void kill(LaunchId id) override {
    killed.push_back(id);
    auto it = procs_.find(id);
    if (it == procs_.end()) return;
    // What it would have printed later (after a SIGTERM, say) never comes.
    std::erase_if(it->second.pending, [&](const auto& te) { return te.first > clock_.now(); });
    drop_exit(it->second);
    ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
    exited.signal = SIGKILL;
    it->second.pending.emplace_back(clock_.now(), exited);
  }

  std::size_t active() const override { return procs_.size(); }

  struct Launch {
    LaunchId id;
    LaunchRequest request;
    Clock::time_point at;
  };
  std::vector<Launch> launches;
  std::vector<LaunchId> terminated, killed;
  std::map<std::string, int> launch_counts;
  std::map<std::string, int> fail_launch_for;   ///< job id -> launches that throw
  bool gated_launches = false;                  ///< supports_gated_launch()
  std::map<std::string, int> die_at_gate;       ///< job id -> gated launches that abort at the gate
  std::map<std::string, int> fail_release_for;  ///< job id -> releases that find it gone (76)
  std::vector<LaunchId> released, cancelled;    ///< release() and cancel() calls
  int max_in_use = 0;
  int polls = 0;
  std::chrono::milliseconds total_wait{0};

 private:
  struct Proc {
    LaunchRequest request;
    int cores = 1;
    Script script;
    std::vector<std::pair<Clock::time_point, ExecutorEvent>> pending;
    bool gated = false;        ///< held at its gate (not running its script yet)
    bool gate_closed = false;  ///< cancel()led
    bool counted = false;      ///< its cores are in in_use_
  };

  /// Starts P's script now: its cores are in use, its lines and exit are scheduled.
  void run(Proc& p, LaunchId id) {
    p.counted = true;
    in_use_ += p.cores;
    max_in_use = std::max(max_in_use, in_use_);
    const auto t = clock_.now();
    for (const auto& line : p.script.lines) {
      ExecutorEvent e = make_event(ExecutorEvent::Kind::line, id);
      e.text = line;
      p.pending.emplace_back(t, e);
    }
    if (p.script.hang) return;
    const auto exit_at = t + p.script.duration;
    for (const auto& line : p.script.closing_lines) {
      ExecutorEvent e = make_event(ExecutorEvent::Kind::line, id);
      e.text = line;
      p.pending.emplace_back(std::max(t, exit_at - p.script.closing_lead), e);
    }
    schedule_exit(p, id, exit_at, p.script);
  }

  static void drop_exit(Proc& p) {
    std::erase_if(p.pending,
                  [](const auto& te) { return te.second.kind == ExecutorEvent::Kind::exited; });
  }
  void schedule_exit(Proc& p, LaunchId id, Clock::time_point t, const Script& s) {
    ExecutorEvent exited = make_event(ExecutorEvent::Kind::exited, id);
    exited.exit_code = s.signal ? std::nullopt : s.exit_code;
    exited.signal = s.signal;
    exited.transient = s.transient;
    exited.cause = s.cause;
    exited.reason = s.reason;
    p.pending.emplace_back(t, exited);
  }

  ManualClock& clock_;
  int capacity_;
  Behaviour behaviour_;
  LaunchId next_id_ = 1;
  int in_use_ = 0;
  std::map<LaunchId, Proc> procs_;
};

/// Records every sink call.
class RecordingSink final : public SchedulerSink {
 public:
  std::optional<std::string> on_prepare(const ScheduledJob& job) override {
    prepared.push_back(job.job_id);
    if (auto it = refuse_prepare.find(job.job_id); it != refuse_prepare.end()) return it->second;
    return std::nullopt;
  }
  void on_launching(const ScheduledJob& job, int attempt, bool resume) override {
    launching.push_back({job.job_id, attempt, resume});
    log.push_back("launching " + job.job_id);
  }
  void on_started(const ScheduledJob& job, const ExecutorEvent&) override {
    started.push_back(job.job_id);
  }
  void on_event(const ScheduledJob& job, const ParsedEvent& event) override {
    events.emplace_back(job.job_id, std::string(to_string(event.type)));
  }
  void on_garbage(const ScheduledJob& job, const std::string& line, const std::string&) override {
    garbage.emplace_back(job.job_id, line);
  }
  void on_attempt_end(const ScheduledJob& job, const AttemptEnd& end) override {
    ends.emplace_back(job.job_id, end);
    log.push_back("end " + job.job_id);
  }

  struct Launching {
    std::string job_id;
    int attempt;
    bool resume;
  };
  std::map<std::string, std::string> refuse_prepare;  ///< job id -> on_prepare's message
  std::vector<std::string> prepared;                  ///< on_prepare calls, in order
  std::vector<Launching> launching;
  std::vector<std::string> started;
  std::vector<std::pair<std::string, std::string>> events, garbage;
  std::vector<std::pair<std::string, AttemptEnd>> ends;
  std::vector<std::string> log;  ///< "launching ID" and "end ID", in call order

  std::vector<AttemptEnd> ends_of(const std::string& job_id) const {
    std::vector<AttemptEnd> out;
    for (const auto& [id, e] : ends) {
      if (id == job_id) out.push_back(e);
    }
    return out;
  }
};

}  // namespace rheo::testing

#include "rheo/scheduler.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "rheo/job_files.hpp"
#include "rheo/start_gate.hpp"

namespace rheo {
namespace {

using std::chrono::duration_cast;
using std::chrono::milliseconds;

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : "signal " + std::to_string(sig);
}

/// Error kinds the worker reports for problems a retry cannot fix. io (a file could not be
/// read or written) and checkpoint (the checkpoint to resume from is unusable: the retry
/// starts afresh) can be.
bool deterministic_error_kind(ErrorKind kind) {
  return kind != ErrorKind::io && kind != ErrorKind::checkpoint;
}

}  // namespace

std::string event_text(const nlohmann::json& body, const char* key, const std::string& fallback) {
  if (!body.is_object()) return fallback;
  auto it = body.find(key);
  if (it == body.end() || it->is_null()) return fallback;
  if (it->is_string()) return it->get<std::string>();
  return it->dump();
}

std::optional<std::int64_t> event_step(const nlohmann::json& body) {
  if (!body.is_object()) return std::nullopt;
  const auto it = body.find("step");
  // A non-negative integer that fits: 1e30 or 2^64-1 would convert to INT64_MIN or -1.
  if (it == body.end() || !it->is_number_unsigned()) return std::nullopt;
  const auto value = it->get<std::uint64_t>();
  if (value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    return std::nullopt;
  return static_cast<std::int64_t>(value);
}

Scheduler::Scheduler(Executor& executor, SchedulerSink& sink, const Clock& clock,
                     SchedulerOptions options)
    : executor_(executor), sink_(sink), clock_(clock), options_(std::move(options)) {
  if (options_.max_attempts < 1) throw std::invalid_argument("max_attempts must be >= 1");
  if (options_.worker_command.empty()) throw std::invalid_argument("worker command is empty");
}

void Scheduler::add(ScheduledJob job) {
  if (job.cores < 1) {
    throw std::invalid_argument("job " + job.job_id + ": cores must be >= 1, found " +
                                std::to_string(job.cores));
  }
  if (!known_.emplace(job.job_id, true).second) {
    throw std::invalid_argument("job " + job.job_id + " added twice");
  }
  bool resume = job.resume;
  requeue(std::move(job), 0, 0, resume, clock_.now());
}

void Scheduler::adopt(ScheduledJob job, LaunchId id, int attempt) {
  if (job.cores < 1) {
    throw std::invalid_argument("job " + job.job_id + ": cores must be >= 1, found " +
                                std::to_string(job.cores));
  }
  if (running_.count(id)) throw std::invalid_argument("launch id adopted twice");
  if (!known_.emplace(job.job_id, true).second) {
    throw std::invalid_argument("job " + job.job_id + " added twice");
  }
  Running run;
  run.job = std::move(job);
  run.attempt = attempt;
  run.resume = run.job.resume;
  run.saw_checkpoint = run.job.resume;
  run.started_at = clock_.now();
  if (options_.timeout && options_.enforce_timeout) {
    run.deadline = run.started_at + *options_.timeout;
  }
  cores_busy_ += std::min(run.job.cores, std::max(1, executor_.capacity()));
  running_.emplace(id, std::move(run));
}

void Scheduler::requeue(ScheduledJob job, int attempts_done, int failures, bool resume,
                        Clock::time_point ready_at, bool no_prestart) {
  Queued q{std::move(job), attempts_done, failures, resume, ready_at, no_prestart};
  // Stable: among equal costs, the earlier-added job stays first.
  auto pos =
      std::upper_bound(queue_.begin(), queue_.end(), q.job.cost,
                       [](double cost, const Queued& other) { return cost > other.job.cost; });
  queue_.insert(pos, std::move(q));
}

SchedulerCounts Scheduler::counts() const {
  SchedulerCounts c;
  c.queued = queue_.size() + prestarted_.size();
  c.prestarted = prestarted_.size();
  c.running = static_cast<std::size_t>(std::count_if(
      running_.begin(), running_.end(), [](const auto& entry) { return !entry.second.result; }));
  c.finished = finished_;
  c.failed = failed_;
  c.stopped = stopped_;
  c.cores_busy = cores_busy_;
  return c;
}

void Scheduler::launch_ready() {
  if (stopping_) return;
  const int capacity = std::max(1, executor_.capacity());
  release_prestarted(capacity - cores_busy_, {});
  const auto now = clock_.now();
  for (std::size_t i = 0; i < queue_.size();) {
    const Queued& q = queue_[i];
    if (q.ready_at > now) {  // in backoff: does not hold back the others
      ++i;
      continue;
    }
    const int need = std::min(q.job.cores, capacity);  // an oversized job runs alone
    if (cores_busy_ + need > capacity) {               // no backfill past the costliest ready job
      // Not in the step that released one: the next worker's exec and loading would compete
      // for a core with the released worker's start. It is prestarted at the next event.
      if (!released_in_step_) prestart_from(i);
      return;
    }
    launch(i);  // removes queue_[i]
  }
}

void Scheduler::prestart_from(std::size_t queue_index) {
  if (!worker_takes_gate_ || !executor_.supports_gated_launch()) return;
  const auto capacity = static_cast<std::size_t>(std::max(1, executor_.capacity()));
  const auto now = clock_.now();
  for (std::size_t i = queue_index; i < queue_.size();) {
    if (prestarted_.size() >= std::min(capacity, running_.size())) return;
    const Queued& q = queue_[i];
    if (q.ready_at > now) {
      ++i;
      continue;
    }
    // The next ready job in order, or none: nothing behind a job that cannot be prestarted
    // overtakes it.
    if (q.job.cores != 1 || !q.job.launcher.empty() || q.no_prestart) return;
    Queued taken = std::move(queue_[i]);
    queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(i));
    if (auto problem = sink_.on_prepare(taken.job)) {
      refuse_unprepared(start_attempt(std::move(taken)), std::move(*problem));  // as launch()
      continue;
    }
    LaunchRequest request = request_for(start_attempt(taken));
    request.gated = true;
    request.argv.emplace_back("--start-gate");
    request.argv.push_back(std::to_string(kStartGateFd));
    LaunchId id = 0;
    try {
      id = executor_.launch(request);
    } catch (const std::exception&) {
      // Nothing was started: the job keeps its place and launches ungated, where a failure to
      // launch is recorded.
      taken.no_prestart = true;
      queue_.insert(queue_.begin() + static_cast<std::ptrdiff_t>(i), std::move(taken));
      return;
    }
    prestarted_.push_back(Prestarted{id, std::move(taken), std::nullopt, false, false});
  }
}

int Scheduler::release_prestarted(int free_cores, const std::vector<ExecutorEvent>& batch) {
  if (stopping_) return 0;
  int taken = 0;
  const auto exits_in_batch = [&](LaunchId id) {
    return std::any_of(batch.begin(), batch.end(), [id](const ExecutorEvent& e) {
      return e.id == id && e.kind == ExecutorEvent::Kind::exited;
    });
  };
  for (auto it = prestarted_.begin(); it != prestarted_.end() && free_cores > 0;) {
    // One that is known gone is not released: its exit (handle_prestarted) requeues its job.
    if (it->cancelled || exits_in_batch(it->id)) {
      ++it;
      continue;
    }
    Running run = start_attempt(it->queued);  // its time (and timeout) counts from now
    // The attempt is recorded before the gate opens: nothing the worker writes is without one.
    if (it->started) {
      sink_.on_launching_started(run.job, run.attempt, run.resume, *it->started);
    } else {
      sink_.on_launching(run.job, run.attempt, run.resume);  // on_started() follows the event
    }
    // A worker found gone here ends as a crashed attempt: its exit comes from a later poll.
    run.gate_failed = !executor_.release(it->id);
    cores_busy_ += 1;
    --free_cores;
    ++taken;
    released_in_step_ = true;
    running_.emplace(it->id, std::move(run));
    it = prestarted_.erase(it);
  }
  return taken;
}

void Scheduler::lend_cores_after_result(LaunchId id, const std::vector<ExecutorEvent>& batch) {
  if (prestarted_.empty() || stopping_) return;
  const auto it = running_.find(id);
  if (it == running_.end() || !it->second.result || it->second.cores_lent > 0) return;
  const bool exits_now = std::any_of(batch.begin(), batch.end(), [id](const ExecutorEvent& e) {
    return e.id == id && e.kind == ExecutorEvent::Kind::exited;
  });
  if (exits_now) return;  // its exit in this batch freed its cores already (step())
  const int cores = std::min(it->second.job.cores, std::max(1, executor_.capacity()));
  const int lent = release_prestarted(cores, batch);
  // running_ is a std::map: the releases' insertions left `it` valid.
  it->second.cores_lent = lent;
}

void Scheduler::handle_prestarted(const ExecutorEvent& event) {
  auto it = std::find_if(prestarted_.begin(), prestarted_.end(),
                         [&](const Prestarted& p) { return p.id == event.id; });
  if (it == prestarted_.end()) return;  // not ours: ignore
  switch (event.kind) {
    case ExecutorEvent::Kind::started:
      it->started = event;
      return;
    case ExecutorEvent::Kind::line:
      // A worker prints nothing before its gate opens; such a line belongs to no attempt.
      sink_.on_garbage(it->queued.job, event.text, "printed before its start gate opened");
      return;
    case ExecutorEvent::Kind::exited:
      break;
  }
  Prestarted gone = std::move(*it);
  prestarted_.erase(it);
  if (gone.cancelled || stopping_) {
    ++stopped_;  // never started: stays pending
    return;
  }
  // Died at its gate (a crash while loading, a killed process): no attempt was made. The job
  // goes back to the queue and runs ungated, where a second failure is an attempt's.
  Queued& q = gone.queued;
  requeue(std::move(q.job), q.attempts_done, q.failures, q.resume, clock_.now(),
          /*no_prestart=*/true);
}

Scheduler::Running Scheduler::start_attempt(Queued q) const {
  Running run;
  run.job = std::move(q.job);
  run.attempt = q.attempts_done + 1;
  run.failures = q.failures;
  run.resume = q.resume;
  run.saw_checkpoint = q.resume;
  // A fresh start (no --resume) writes its checkpoints from step 0 again.
  if (!run.resume) run.job.checkpoint_step.reset();
  run.started_at = clock_.now();
  if (options_.timeout && options_.enforce_timeout) {
    run.deadline = run.started_at + *options_.timeout;
  }
  return run;
}

LaunchRequest Scheduler::request_for(const Running& run) const {
  LaunchRequest request;
  request.job_id = run.job.job_id;
  request.job_dir = run.job.job_dir;
  request.argv = run.job.launcher;
  request.argv.insert(request.argv.end(), options_.worker_command.begin(),
                      options_.worker_command.end());
  request.argv.emplace_back("--job");
  request.argv.push_back((run.job.job_dir / kJobFile).string());
  if (run.resume) request.argv.emplace_back("--resume");
  request.cores = run.job.cores;
  request.N = run.job.N;
  request.ranks = run.job.ranks;
  request.resume = run.resume;
  request.timeout = options_.timeout;
  return request;
}

void Scheduler::launch(std::size_t queue_index) {
  Queued q = std::move(queue_[queue_index]);
  queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(queue_index));
  Running run = start_attempt(std::move(q));
  const LaunchRequest request = request_for(run);

  if (auto problem = sink_.on_prepare(run.job)) {
    refuse_unprepared(std::move(run), std::move(*problem));
    return;
  }
  sink_.on_launching(run.job, run.attempt, run.resume);
  LaunchId id = 0;
  try {
    id = executor_.launch(request);
  } catch (const std::exception& e) {
    AttemptEnd end;
    end.outcome = AttemptOutcome::launch_failed;
    end.message = std::string("could not launch the worker: ") + e.what();
    finish(run, std::move(end), run.saw_checkpoint);
    return;
  }
  cores_busy_ += std::min(run.job.cores, std::max(1, executor_.capacity()));
  running_.emplace(id, std::move(run));
}

void Scheduler::refuse_unprepared(Running run, std::string problem) {
  sink_.on_launching(run.job, run.attempt, run.resume);
  run.not_prepared = true;
  AttemptEnd end;
  end.outcome = AttemptOutcome::launch_failed;
  end.message = std::move(problem);
  finish(run, std::move(end), run.saw_checkpoint);
}

milliseconds Scheduler::backoff(int attempts_done) const {
  double ms = static_cast<double>(options_.backoff_initial.count()) *
              std::pow(options_.backoff_factor, std::max(0, attempts_done - 1));
  ms = std::min(ms, static_cast<double>(options_.backoff_max.count()));
  return milliseconds(static_cast<std::int64_t>(ms));
}

void Scheduler::finish(Running& run, AttemptEnd end, bool saw_checkpoint) {
  end.attempt = run.attempt;
  const bool transient = !run.not_prepared && (end.outcome == AttemptOutcome::crashed ||
                                               end.outcome == AttemptOutcome::lost ||
                                               end.outcome == AttemptOutcome::launch_failed);
  const bool resumed_elsewhere = end.outcome == AttemptOutcome::checkpointed && !stopping_;

  if (end.outcome == AttemptOutcome::result) {
    end.disposition = JobDisposition::finished;
  } else if (stopping_ && (end.outcome == AttemptOutcome::checkpointed ||
                           end.outcome == AttemptOutcome::interrupted || transient)) {
    end.disposition = JobDisposition::stopped;
  } else if (resumed_elsewhere && run.checkpointed_now) {
    // Stopped itself after a new checkpoint (a Slurm time limit, say): progress, not failure.
    end.disposition = JobDisposition::retry;
    end.resume_next = true;
  } else if ((transient || resumed_elsewhere) && run.failures + 1 < options_.max_attempts) {
    // A stop from outside without a new checkpoint is no progress: a failed attempt, retried
    // with backoff like a crash.
    ++run.failures;
    end.disposition = JobDisposition::retry;
    end.resume_next = saw_checkpoint;
    end.retry_delay = backoff(run.failures);
  } else {
    end.disposition = JobDisposition::failed;
    if (transient || resumed_elsewhere) {
      const int failed = run.failures + 1;
      end.message += " (gave up after " + std::to_string(failed) + " failed attempt" +
                     (failed == 1 ? "" : "s") + ")";
    }
  }

  sink_.on_attempt_end(run.job, end);

  switch (end.disposition) {
    case JobDisposition::finished:
      ++finished_;
      break;
    case JobDisposition::failed:
      ++failed_;
      break;
    case JobDisposition::stopped:
      ++stopped_;
      break;
    case JobDisposition::retry:
      requeue(std::move(run.job), run.attempt, run.failures, end.resume_next,
              clock_.now() + end.retry_delay);
      break;
  }
}

void Scheduler::handle_line(Running& run, const std::string& text) {
  DecodedLine decoded = decode_event_line(text);
  if (!decoded.event) {
    sink_.on_garbage(run.job, text, decoded.error);
    return;
  }
  const ParsedEvent& event = *decoded.event;
  switch (event.type) {
    case EventType::result:
      if (run.result || run.result_problem) {
        sink_.on_garbage(run.job, text, "second result event ignored");
        return;
      }
      try {
        run.result = decode_result_event(event.body);
      } catch (const ResultEventError& e) {
        run.result_problem = e.what();
      }
      return;  // reported with the attempt's end
    case EventType::checkpoint: {
      run.saw_checkpoint = true;
      // Progress only past the newest checkpoint known: a worker that writes the same step
      // again (and exits 75) must not be relaunched at once, forever.
      if (const auto value = event_step(event.body)) {
        if (!run.job.checkpoint_step || *value > *run.job.checkpoint_step) {
          run.job.checkpoint_step = *value;
          run.checkpointed_now = true;
        }
      }
      break;
    }
    case EventType::error:
      if (!run.error) run.error = decode_error_event(event.body);
      break;
    case EventType::hello: {
      const auto gate = event.body.find("start_gate");
      if (gate != event.body.end() && gate->is_boolean() && gate->get<bool>()) {
        worker_takes_gate_ = true;
      }
      break;
    }
    case EventType::progress:
      break;
  }
  sink_.on_event(run.job, event);
}

void Scheduler::handle_exit(LaunchId id, Running run, const ExecutorEvent& event) {
  (void)id;
  cores_busy_ -= std::min(run.job.cores, std::max(1, executor_.capacity()));
  AttemptEnd end;
  end.exit_code = event.exit_code;
  end.signal = event.signal;
  const std::string how = event.signal      ? "killed by " + signal_name(*event.signal)
                          : event.exit_code ? "exit code " + std::to_string(*event.exit_code)
                                            : (event.reason.empty() ? "exited" : event.reason);
  const bool exit75 = event.exit_code && *event.exit_code == kExitCheckpointed;
  const bool executor_timeout = event.cause == ExitCause::time_limit;

  if (run.result) {
    end.outcome = AttemptOutcome::result;
    end.result = std::move(run.result);
  } else if (run.result_problem) {
    end.outcome = AttemptOutcome::invalid_result;
    end.message = "invalid result: " + *run.result_problem;
  } else if (run.terminate_for_timeout || (executor_timeout && !run.terminate_for_stop)) {
    end.outcome = AttemptOutcome::timeout;
    end.message = "timeout: exceeded " +
                  (options_.timeout ? std::to_string(options_.timeout->count()) + " s"
                                    : std::string("the executor's time limit")) +
                  " (" + how + (exit75 ? ", checkpoint written" : "") + ")";
  } else if (run.terminate_for_stop) {
    end.outcome = exit75 ? AttemptOutcome::checkpointed : AttemptOutcome::interrupted;
    end.message = "stopped by the orchestrator (" + how + ")";
  } else if (run.error) {
    const WorkerError& error = *run.error;
    end.outcome =
        deterministic_error_kind(error.kind) ? AttemptOutcome::failed : AttemptOutcome::crashed;
    end.message = error.kind_name + " error: " + error.message;
    if (error.kind == ErrorKind::checkpoint) {
      // The checkpoint cannot be resumed from (truncated, inconsistent): the retry starts
      // afresh instead of failing on the same file every time.
      run.saw_checkpoint = false;
      end.message += "; the next attempt starts afresh";
    }
  } else if (exit75) {
    end.outcome = AttemptOutcome::checkpointed;
    end.message = "worker stopped by a signal from outside after checkpointing (exit 75)";
    if (!event.reason.empty()) end.message += ": " + event.reason;
    if (!run.checkpointed_now)
      end.message += run.job.checkpoint_step
                         ? "; no checkpoint past step " + std::to_string(*run.job.checkpoint_step) +
                               " (no progress: counts as a failed attempt)"
                         : "; no checkpoint written (no progress: counts as a failed attempt)";
  } else if (event.exit_code && *event.exit_code == kExitBadSpec) {
    end.outcome = AttemptOutcome::failed;
    end.message = "worker rejected the job specification (exit code 2, see worker.stderr)";
  } else if (event.transient && !event.signal && !event.exit_code) {
    end.outcome = AttemptOutcome::lost;
    end.message =
        "worker lost: " + (event.reason.empty() ? std::string("no exit status") : event.reason);
  } else if (event.exit_code && *event.exit_code == kExitOk) {
    end.outcome = AttemptOutcome::crashed;
    end.message = "worker exited 0 without a result event";
  } else {
    end.outcome = AttemptOutcome::crashed;
    const bool said_how = event.reason.empty() || how == event.reason;
    end.message = "worker crashed: " + how + (said_how ? "" : " (" + event.reason + ")");
  }
  if (run.gate_failed && end.outcome != AttemptOutcome::result &&
      end.outcome != AttemptOutcome::invalid_result) {
    end.message += " (prestarted: its start gate could not be opened, the worker was gone)";
  }
  // Reported after the freed cores are refilled (step()), so that recording a result is not
  // on the path from one job's exit to the next job's start.
  ended_.push_back(Ended{std::move(run), std::move(end)});
}

void Scheduler::flush_ended() {
  std::vector<Ended> ended;
  ended.swap(ended_);
  for (auto& e : ended) {
    const bool saw_checkpoint = e.run.saw_checkpoint;
    finish(e.run, std::move(e.end), saw_checkpoint);
  }
}

void Scheduler::handle(const ExecutorEvent& event) {
  auto it = running_.find(event.id);
  if (it == running_.end()) {
    handle_prestarted(event);  // or not ours (or already reported): ignored
    return;
  }
  switch (event.kind) {
    case ExecutorEvent::Kind::started:
      sink_.on_started(it->second.job, event);
      break;
    case ExecutorEvent::Kind::line:
      handle_line(it->second, event.text);
      break;
    case ExecutorEvent::Kind::exited: {
      Running run = std::move(it->second);
      running_.erase(it);
      handle_exit(event.id, std::move(run), event);
      break;
    }
  }
}

void Scheduler::check_timers() {
  const auto now = clock_.now();
  for (auto& [id, run] : running_) {
    if (run.deadline && now >= *run.deadline && !run.terminate_for_timeout && !run.kill_at) {
      run.terminate_for_timeout = true;
      run.kill_at = now + options_.kill_grace;
      executor_.terminate(id);
    }
    if (run.kill_at && now >= *run.kill_at && !run.killed) {
      run.killed = true;
      executor_.kill(id);
    }
  }
}

milliseconds Scheduler::wait_budget() const {
  const auto now = clock_.now();
  auto soonest = now + options_.max_poll_wait;
  auto consider = [&](Clock::time_point t) { soonest = std::min(soonest, t); };
  for (const auto& [id, run] : running_) {
    if (run.deadline && !run.terminate_for_timeout) consider(*run.deadline);
    if (run.kill_at && !run.killed) consider(*run.kill_at);
  }
  if (!stopping_) {
    for (const auto& q : queue_) {
      if (q.ready_at > now) consider(q.ready_at);
    }
  }
  if (soonest <= now) return milliseconds(0);
  // Round up so a wait never ends just before the timer it waits for.
  auto wait = duration_cast<milliseconds>(soonest - now);
  if (now + wait < soonest) wait += milliseconds(1);
  return wait;
}

bool Scheduler::step() {
  released_in_step_ = false;
  check_timers();
  launch_ready();
  if (running_.empty() && prestarted_.empty()) {
    if (stopping_) {
      stopped_ += queue_.size();  // never launched: they stay pending
      queue_.clear();
    }
    if (queue_.empty()) return false;
  }
  auto events = executor_.poll(wait_budget());
  if (!prestarted_.empty()) {
    // The cores this batch's exits free go to the prestarted workers before any event is
    // handled (handling writes to the sink); handle_exit() gives the cores back. A core an
    // exiting worker lent (lend_cores_after_result) is counted in cores_busy_ twice, for the
    // exiting worker and for the one that took it, so it is not given out again here.
    const int capacity = std::max(1, executor_.capacity());
    int freed = 0;
    for (const auto& event : events) {
      if (event.kind != ExecutorEvent::Kind::exited) continue;
      if (auto it = running_.find(event.id); it != running_.end()) {
        freed += std::min(it->second.job.cores, capacity);
      }
    }
    if (freed > 0) release_prestarted(capacity - cores_busy_ + freed, events);
  }
  for (const auto& event : events) {
    handle(event);
    if (event.kind == ExecutorEvent::Kind::line) lend_cores_after_result(event.id, events);
  }
  check_timers();
  launch_ready();
  flush_ended();
  return !(queue_.empty() && running_.empty() && prestarted_.empty());
}

void Scheduler::stop() {
  ++stop_requests_;
  const auto now = clock_.now();
  stopping_ = true;
  for (auto& p : prestarted_) {
    if (!p.cancelled) {
      p.cancelled = true;
      executor_.cancel(p.id);  // the worker exits 76: never started
    } else if (stop_requests_ > 1 && !p.killed) {
      p.killed = true;
      executor_.kill(p.id);
    }
  }
  for (auto& [id, run] : running_) {
    if (stop_requests_ == 1) {
      if (!run.terminate_for_timeout) {
        run.terminate_for_stop = true;
        if (!run.kill_at) run.kill_at = now + options_.kill_grace;
        executor_.terminate(id);
      }
    } else if (!run.killed) {
      run.terminate_for_stop = !run.terminate_for_timeout;
      run.killed = true;
      executor_.kill(id);
    }
  }
}

void Scheduler::run_to_completion() {
  while (step()) {
  }
}

}  // namespace rheo

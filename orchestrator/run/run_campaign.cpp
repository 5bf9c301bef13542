// run_campaign (rheo/runner.hpp): `rheosweep run` from campaign file to exit code. The parts it
// puts together live beside it: signal_guard, progress_line, store_sink, recovery (with
// leftover_workers), backend, mpi_launcher; the writer lock and the worker lookup are in
// writer_lock.cpp and find_worker.cpp.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "backend.hpp"
#include "job_text.hpp"
#include "mpi_launcher.hpp"
#include "progress_line.hpp"
#include "recorded_series.hpp"
#include "recovery.hpp"
#include "rheo/campaign.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/placement_driver.hpp"
#include "rheo/reanalyze.hpp"
#include "rheo/runner.hpp"
#include "rheo/scheduler.hpp"
#include "rheo/store.hpp"
#include "signal_guard.hpp"
#include "store_sink.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace run_detail;

int run_campaign(const RunOptions& options) {
  const Campaign campaign = load_campaign(options.campaign_file);
  if (options.worker_command.empty()) throw RunError("no worker command");
  const int cores = options.cores > 0 ? options.cores : hardware_cores();

  WriterLock lock(options.db);
  auto store = Store::open(options.db, Store::Mode::read_write);
  if (const int stale = store->stale_result_count(kAnalysisVersion); stale > 0) {
    const ReanalysisSummary re = reanalyze(*store, std::nullopt, true);
    spdlog::info(
        "reanalyzed {} result{} of an older analysis from their stored series ({} "
        "changed classification)",
        re.results, re.results == 1 ? "" : "s", re.status_changed);
    for (const auto& line : re.not_reanalyzed)
      spdlog::warn("job {}; its stored result is kept (`rheosweep reanalyze` lists it)", line);
  }
  const fs::path jobs_root = fs::absolute(jobs_root_for(options.db));
  fs::create_directories(jobs_root);
  // The job trees are locked like the database: by this run's own tree now, and by the tree of
  // each job directory the database records (a copied database names the original's) before
  // the job is scheduled, so two databases never run workers in one directory.
  JobTreeLock trees(options.db);
  trees.hold(jobs_root);

  Backend backend = make_backend(options, campaign, cores);
  SignalGuard signals;
  const auto adopted = recover(*store, *backend.executor, options.backend);
  const std::int64_t campaign_id = store->sync_campaign(campaign, jobs_root);
  if (const int tidied = retire_leftover_series(*store, campaign_id); tidied > 0) {
    spdlog::info("removed the series file of {} finished jobs whose series the database holds",
                 tidied);
  }
  PlacementDriver placement(campaign, *store, campaign_id, jobs_root);
  placement.top_up();
  auto runnable = store->runnable_jobs(campaign_id, /*with_spec=*/false);

  // After the sync every job of the campaign is pending, running or finished (a failed one was
  // set back to pending): the finished ones are those not runnable.
  std::unordered_set<std::string_view> grid_ids;
  grid_ids.reserve(campaign.jobs.size());
  for (const PlannedJob& job : campaign.jobs) grid_ids.insert(job.job_id);
  std::size_t finished_before = campaign.jobs.size();
  for (const auto& r : runnable) finished_before -= grid_ids.count(r.job_id);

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

  const ExecutorCapabilities can = backend.executor->capabilities();
  const RunControls controls = run_controls(options, backend.retry_settings);
  SchedulerOptions sched;
  sched.worker_command = options.worker_command;
  sched.max_attempts = controls.max_attempts;
  sched.timeout = controls.timeout;
  sched.kill_grace = options.kill_grace;
  sched.backoff_initial = controls.backoff_initial;
  sched.enforce_timeout = !can.enforces_time_limit;
  if (can.enforces_time_limit && options.timeout) {
    spdlog::warn(
        "--timeout is not used with --backend {}: it applies its own time limits (for Slurm, "
        "each size class's time_limit: docs/slurm.md)",
        options.backend);
  }

  std::unordered_map<std::string, JobRow> rows;
  rows.reserve(runnable.size());
  std::vector<ScheduledJob> jobs;
  std::size_t relocated = 0;
  // The job directories under the jobs root, listed once: a job whose directory is not among
  // them has no result.json to look for (10^5 fresh jobs cost one directory read, not 10^5
  // stat calls).
  std::unordered_set<std::string> present;
  {
    std::error_code list_ec;
    for (fs::directory_iterator it(jobs_root, list_ec), end; !list_ec && it != end;
         it.increment(list_ec)) {
      present.insert(it->path().filename().string());
    }
  }
  auto may_exist = [&](const fs::path& dir) {
    return dir.parent_path() != jobs_root || present.count(dir.filename().string()) != 0;
  };
  // The job to schedule for R, or nothing when it needs no run (a result kept on disk was
  // recorded). Its directory and JOB.json are made when it launches (StoreSink::on_prepare),
  // so that a run of 10^5 jobs starts its first worker without writing the others' files.
  auto prepare = [&](const JobRow& r) -> std::optional<ScheduledJob> {
    // The recorded job directory while it exists. One that is gone while DB.jobs/<job_id>
    // beside the database exists means the sweep folder was moved (`mv`): the job continues
    // there, from the checkpoints found there, instead of from scratch at the old path.
    fs::path dir = r.job_dir.empty() ? jobs_root / r.job_id : fs::path(r.job_dir);
    if (dir.parent_path() != jobs_root) trees.hold(dir.parent_path());
    std::error_code exists_ec;
    if (!adopted.count(r.job_id) && dir != jobs_root / r.job_id && !fs::exists(dir, exists_ec) &&
        fs::is_directory(jobs_root / r.job_id, exists_ec)) {
      dir = jobs_root / r.job_id;
      store->set_job_dir(r.job_id, dir);
      ++relocated;
    }
    if (!adopted.count(r.job_id) && may_exist(dir) &&
        record_kept_result(*store, options.backend, r, dir)) {
      progress.finished(r.cost);
      return std::nullopt;
    }
    const int ranks = std::max(1, r.mpi_ranks);
    const int job_cores = backend.executor->cores_for(r.N, ranks);
    ScheduledJob job{r.job_id, dir, job_cores, r.cost, r.has_checkpoint, {}};
    job.N = r.N;
    job.ranks = ranks;
    job.checkpoint_step = r.last_checkpoint_step;
    if (!can.launches_mpi_ranks && ranks > 1) job.launcher = mpi_launcher(options, ranks);
    return job;
  };
  std::set<std::string> scheduled;
  for (auto& r : runnable) {
    scheduled.insert(r.job_id);
    if (auto job = prepare(r)) {
      jobs.push_back(std::move(*job));
      rows.emplace(r.job_id, std::move(r));
    }
  }
  runnable.clear();

  if (relocated > 0) {
    spdlog::info(
        "{} job director{} no longer at the recorded path, continued under {} (the "
        "sweep folder was moved)",
        relocated, relocated == 1 ? "y" : "ies", jobs_root.string());
  }
  StoreSink sink(*store, options.backend, std::move(rows), progress);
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

  // Jobs placement creates once results are in (target-I probes, further realizations,
  // arrest-boundary probes) join the running scheduler.
  std::size_t ended_seen = 0;
  auto place_more = [&]() -> std::size_t {
    std::size_t added = 0;
    if (scheduler.stopping()) return added;
    for (const std::string& id : placement.top_up()) {
      if (!scheduled.insert(id).second) continue;
      auto row = store->job(id);
      if (!row || is_terminal(row->status)) continue;
      progress.add_job(row->cost);
      if (auto job = prepare(*row)) {
        sink.add_row(std::move(*row));
        scheduler.add(std::move(*job));
        ++added;
      }
    }
    return added;
  };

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
      const bool more = scheduler.step();
      const auto now = scheduler.counts();
      if (now.finished + now.failed != ended_seen || !more) {
        ended_seen = now.finished + now.failed;
        if (place_more() == 0 && !more) break;
      }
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
  const std::size_t failed = sink.failed();
  spdlog::info("campaign {}: {} finished, {} failed in this run", campaign.name,
               counts.finished + counts.failed - sink.failed(), failed);
  return failed > 0 ? 1 : 0;
}

}  // namespace rheo

// Scheduler benchmark (docs/benchmarks.md, "scheduler"). Prints:
//  1. `plan` and first insertion (Store::sync_campaign into a new database) of a campaign
//     (default campaigns/paper.json), in milliseconds;
//  2. scheduling overhead: JOBS fake-worker jobs of SECONDS each on SLOTS slots through the real
//     orchestrator (`rheosweep run -j SLOTS --worker rheosweep-fake-worker`), and the same
//     worker commands under GNU parallel (`parallel -j SLOTS`), in the same run. For each, the
//     makespan over the ideal (JOBS x SECONDS / SLOTS); the target for rheosweep is <= 1.05.
//     Then the same makespans over the ideal that counts each worker's own process cost (its
//     exec, start and exit: the fake worker run alone with 0 s, 20 times, measured first), and
//     the launcher's own time per job: makespan x SLOTS / JOBS - SECONDS - process cost. Any
//     launcher pays the process cost; only the last figure is the scheduler's.
//
// Usage: bench_sched [--campaign FILE] [--jobs 500] [--seconds 0.2] [--slots 2] [--keep DIR]
#include <fcntl.h>
#include <malloc.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"
#include "rheo/job_spec.hpp"
#include "rheo/store.hpp"
#include "rheo/util/heap.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int shell(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + WTERMSIG(rc);
}

extern "C" char** environ;

/// Mean wall time of running ARGV to its exit, alone, RUNS times (posix_spawn + waitpid: no
/// shell in between).
double mean_process_seconds(const std::vector<std::string>& argv, int runs) {
  std::vector<char*> args;
  args.reserve(argv.size());
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  double total = 0;
  for (int k = 0; k < runs; ++k) {
    const auto t0 = Clock::now();
    pid_t pid = 0;
    if (posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ) != 0) return -1;
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    total += ms_since(t0) / 1000.0;
  }
  posix_spawn_file_actions_destroy(&actions);
  return total / runs;
}

}  // namespace

int main(int argc, char** argv) try {
  fs::path campaign_file = RHEO_SOURCE_DIR "/campaigns/paper.json";
  int jobs = 500, slots = 2;
  double seconds = 0.2;
  std::optional<fs::path> keep;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--campaign")
      campaign_file = v;
    else if (a == "--jobs")
      jobs = std::stoi(v);
    else if (a == "--seconds")
      seconds = std::stod(v);
    else if (a == "--slots")
      slots = std::stoi(v);
    else if (a == "--keep")
      keep = v;
    else {
      std::cerr << "bench_sched: unknown option " << a << '\n';
      return 2;
    }
  }
  char tmpl[] = "/tmp/rheo-bench-sched-XXXXXX";
  const fs::path dir = keep ? *keep : fs::path(::mkdtemp(tmpl));
  fs::create_directories(dir);

  // --- 1. plan and first insertion ---------------------------------------------------------
  {
    auto t0 = Clock::now();
    const rheo::Campaign campaign = rheo::load_campaign(campaign_file);
    const json summary = rheo::plan_summary(campaign);
    const double plan_ms = ms_since(t0);

    const fs::path db = dir / "paper.db";
    fs::remove(db);
    t0 = Clock::now();
    auto store = rheo::Store::open(db, rheo::Store::Mode::read_write);
    const double open_ms = ms_since(t0);
    t0 = Clock::now();
    store->sync_campaign(campaign, dir / "paper.db.jobs");
    const double sync_ms = ms_since(t0);
    t0 = Clock::now();
    const auto entries = store->plan(campaign);
    const double plan_db_ms = ms_since(t0);
    t0 = Clock::now();
    store->sync_campaign(campaign, dir / "paper.db.jobs");
    const double resync_ms = ms_since(t0);
    // One attempt's two rows (begin_attempt, end_attempt: the write transactions on the path
    // from one job to the next), with glibc's default heap trimming and as rheosweep runs.
    auto attempt_ms = [&](std::size_t first, std::size_t count) {
      const auto start = Clock::now();
      for (std::size_t k = first; k < first + count; ++k) {
        const auto id = store->begin_attempt(campaign.jobs[k].job_id, "local", "bench", 1, "");
        store->end_attempt(id, 75, rheo::AttemptOutcome::checkpointed, "bench",
                           rheo::JobStatus::pending);
      }
      return ms_since(start) / static_cast<double>(count);
    };
    const std::size_t pairs = std::min<std::size_t>(200, campaign.jobs.size() / 2);
    mallopt(M_TRIM_THRESHOLD, 128 * 1024);  // glibc's default
    const double trimmed_ms = attempt_ms(0, pairs);
    rheo::util::keep_freed_heap_memory();
    const double kept_ms = attempt_ms(pairs, pairs);
    std::printf("campaign %s: %zu simulations\n", campaign_file.string().c_str(),
                campaign.jobs.size());
    std::printf("  load + validate + expand + plan_summary : %8.1f ms\n", plan_ms);
    std::printf("  create database (schema, views)         : %8.1f ms\n", open_ms);
    std::printf("  first insertion (sync_campaign)         : %8.1f ms\n", sync_ms);
    std::printf("  plan against the database (%zu entries) : %8.1f ms\n", entries.size(),
                plan_db_ms);
    std::printf("  second sync (nothing new)               : %8.1f ms\n", resync_ms);
    std::printf(
        "  one attempt's rows (begin + end, mean of %zu): %.3f ms with glibc's heap "
        "trimming, %.3f ms with the freed heap kept (rheosweep)\n",
        pairs, trimmed_ms, kept_ms);
    (void)summary;
  }

  // --- 2. scheduling overhead ----------------------------------------------------------------
  const fs::path campaign = dir / "bench.json";
  {
    json doc = {
        {"name", "bench"},
        {"seed", 1},
        {"realizations", 1},
        {"run", {{"min_steps", 1000}, {"max_steps", 2000}}},
        {"states",
         {{{"P", 1e-4}, {"N", 300}, {"mu_ext", {{"from", 0.001}, {"to", 1.0}, {"count", jobs}}}}}}};
    std::ofstream(campaign) << doc.dump(2);
  }
  const fs::path db = dir / "bench.db";
  for (const auto& p : {db, fs::path(db.string() + "-wal"), fs::path(db.string() + "-shm")}) {
    fs::remove(p);
  }
  fs::remove_all(db.string() + ".jobs");
  const std::string env = "RHEO_FAKE_SECONDS=" + std::to_string(seconds) + " ";
  const double ideal_s = jobs * seconds / slots;

  auto t0 = Clock::now();
  const int rc =
      shell(env + quote(RHEOSWEEP_EXE) + " run " + quote(campaign.string()) + " --db " +
            quote(db.string()) + " -j " + std::to_string(slots) + " --worker " +
            quote(RHEO_FAKE_WORKER) + " > " + quote((dir / "run.log").string()) + " 2>&1");
  const double rheosweep_s = ms_since(t0) / 1000.0;
  if (rc != 0) {
    std::fprintf(stderr, "rheosweep run failed (exit %d), see %s\n", rc,
                 (dir / "run.log").string().c_str());
    return 1;
  }

  // The same worker commands under GNU parallel, in job directories of their own.
  const fs::path par_root = dir / "parallel.jobs";
  fs::remove_all(par_root);
  const fs::path list = dir / "parallel.list";
  {
    std::ofstream out(list);
    for (const auto& entry : fs::directory_iterator(db.string() + ".jobs")) {
      if (!fs::is_regular_file(entry.path() / "JOB.json")) continue;  // the tree's lock file
      const fs::path job_dir = par_root / entry.path().filename();
      fs::create_directories(job_dir);
      json spec = json::parse(std::ifstream(entry.path() / "JOB.json"));
      spec["job_dir"] = job_dir.string();
      std::ofstream(job_dir / "JOB.json") << spec.dump(2);
      out << (job_dir / "JOB.json").string() << '\n';
    }
  }
  t0 = Clock::now();
  const int prc =
      shell(env + "parallel -j " + std::to_string(slots) + " " + quote(RHEO_FAKE_WORKER) +
            " --job {} '>' {//}/stdout '2>' {//}/stderr :::: " + quote(list.string()));
  const double parallel_s = ms_since(t0) / 1000.0;
  if (prc != 0) {
    std::fprintf(stderr, "GNU parallel failed (exit %d)\n", prc);
    return 1;
  }

  // Measured job times: each worker's own wall time (from its main(), or from the opening of
  // its start gate when rheosweep prestarted it, to its result).
  double rheosweep_job_s = 0, parallel_job_s = 0;
  {
    auto store = rheo::Store::open(db, rheo::Store::Mode::read_only);
    auto r = store->query("SELECT sum(wall_s) FROM results");
    rheosweep_job_s = r.rows.at(0).at(0).get<double>();
    for (const auto& entry : fs::directory_iterator(par_root)) {
      json result = json::parse(std::ifstream(entry.path() / "result.json"));
      parallel_job_s += result.at("wall_s").get<double>();
    }
  }
  // The worker's own process cost, on one of the parallel job directories (0 s of work).
  const fs::path probe_job = *fs::directory_iterator(par_root);
  ::setenv("RHEO_FAKE_SECONDS", "0", 1);
  const double process_s =
      mean_process_seconds({RHEO_FAKE_WORKER, "--job", (probe_job / "JOB.json").string()}, 20);
  const double ideal_with_process_s = jobs * (seconds + process_s) / slots;

  std::printf("scheduling: %d fake-worker jobs of %.3g s on %d slots, ideal makespan %.2f s\n",
              jobs, seconds, slots, ideal_s);
  std::printf("  rheosweep run (SQLite, JOB.json, series import): %7.2f s  ratio %.3f%s\n",
              rheosweep_s, rheosweep_s / ideal_s,
              rheosweep_s / ideal_s <= 1.05 ? "" : "  (> 1.05)");
  std::printf("  GNU parallel -j %d (same worker commands)      : %7.2f s  ratio %.3f\n", slots,
              parallel_s, parallel_s / ideal_s);
  std::printf(
      "  measured job times (worker start or gate to result): rheosweep %.2f s, parallel %.2f s"
      " in all; makespan / (measured sum / slots): rheosweep %.3f, parallel %.3f\n",
      rheosweep_job_s, parallel_job_s, rheosweep_s / (rheosweep_job_s / slots),
      parallel_s / (parallel_job_s / slots));
  std::printf(
      "  worker process cost (exec to exit, 0 s of work, alone): %.1f ms; ideal makespan with it "
      "%.2f s; ratio rheosweep %.3f, parallel %.3f; launcher time per job: rheosweep %.1f ms, "
      "parallel %.1f ms\n",
      1000 * process_s, ideal_with_process_s, rheosweep_s / ideal_with_process_s,
      parallel_s / ideal_with_process_s, 1000 * (rheosweep_s * slots / jobs - seconds - process_s),
      1000 * (parallel_s * slots / jobs - seconds - process_s));
  if (!keep) fs::remove_all(dir);
  return 0;
} catch (const std::exception& e) {
  std::cerr << "bench_sched: " << e.what() << '\n';
  return 1;
}

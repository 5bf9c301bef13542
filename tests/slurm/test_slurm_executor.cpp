// The Slurm executor against a real Slurm (one node on this host, started by
// scripts/slurm-up.sh when this process runs as root and no Slurm answers).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "rheo/job_spec.hpp"
#include "rheo/protocol.hpp"
#include "rheo/slurm_executor.hpp"
#include "slurm_cluster.hpp"

namespace rheo {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct Collected {
  std::vector<ExecutorEvent> started, exited;
  std::map<LaunchId, std::vector<std::string>> lines;
  std::map<LaunchId, std::vector<std::string>> order;  ///< kinds in arrival order
};

class SlurmExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    REQUIRE_SLURM();
    root_ = fs::temp_directory_path() /
            ("rheo-slurm-test-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
    settings_.poll_interval_s = 0.5;
    settings_.exit_file_grace_s = 1.0;
    settings_.pack_wait_s = 0.5;
    settings_.checkpoint_signal_lead_s = 30;
    settings_.max_queued_cores = 8;
    settings_.size_classes = {SlurmSizeClass{1000000, "00:05:00", 1, 1}};
  }
  void TearDown() override {
    if (!root_.empty()) {
      // Cancel whatever this test left in the queue (and nothing else).
      std::error_code error;
      for (const auto& entry : fs::directory_iterator(root_ / "jobs", error)) {
        std::ifstream in(entry.path() / "slurm.job_id");
        std::string slurm_id;
        if (in >> slurm_id) std::system(("scancel " + slurm_id + " >/dev/null 2>&1").c_str());
      }
      fs::remove_all(root_);
    }
  }

  LaunchRequest request(const std::string& job_id, std::vector<std::string> worker_args) {
    LaunchRequest r;
    r.job_id = job_id;
    r.job_dir = root_ / "jobs" / job_id;
    fs::create_directories(r.job_dir);
    r.argv = {RHEO_TEST_WORKER, job_id};
    r.argv.insert(r.argv.end(), worker_args.begin(), worker_args.end());
    return r;
  }

  /// Polls until COUNT exited events arrived or LIMIT passed.
  static void collect(SlurmExecutor& executor, Collected& got, std::size_t exited_count,
                      std::chrono::seconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (got.exited.size() < exited_count && std::chrono::steady_clock::now() < deadline) {
      for (auto& event : executor.poll(500ms)) {
        switch (event.kind) {
          case ExecutorEvent::Kind::started:
            got.order[event.id].push_back("started");
            got.started.push_back(event);
            break;
          case ExecutorEvent::Kind::line:
            got.order[event.id].push_back("line");
            got.lines[event.id].push_back(event.text);
            break;
          case ExecutorEvent::Kind::exited:
            got.order[event.id].push_back("exited");
            got.exited.push_back(event);
            break;
        }
      }
    }
  }

  static void wait_started(SlurmExecutor& executor, Collected& got, std::size_t count) {
    const auto deadline = std::chrono::steady_clock::now() + 60s;
    while (got.started.size() < count && std::chrono::steady_clock::now() < deadline) {
      for (auto& event : executor.poll(500ms)) {
        if (event.kind == ExecutorEvent::Kind::started) got.started.push_back(event);
        if (event.kind == ExecutorEvent::Kind::line) got.lines[event.id].push_back(event.text);
        if (event.kind == ExecutorEvent::Kind::exited) got.exited.push_back(event);
      }
    }
    ASSERT_EQ(got.started.size(), count) << "workers did not start within 60 s";
  }

  /// The exited event of ID (a failure, and an empty event, when there is none).
  static const ExecutorEvent& exited_of(const Collected& got, LaunchId id) {
    for (const auto& event : got.exited)
      if (event.id == id) return event;
    ADD_FAILURE() << "no exited event for launch " << id;
    static const ExecutorEvent none{};
    return none;
  }

  static std::string event_names(const std::vector<std::string>& lines) {
    std::string names;
    for (const auto& line : lines) {
      const auto decoded = decode_event_line(line);
      names += (names.empty() ? "" : ",") +
               (decoded.event ? std::string(to_string(decoded.event->type)) : "garbage");
    }
    return names;
  }

  fs::path root_;
  SlurmSettings settings_;
};

TEST_F(SlurmExecutorTest, SmallJobRunsToCompletion) {
  settings_.pack_max_seconds = 0;  // a batch job of its own
  SlurmExecutor executor(settings_);
  EXPECT_EQ(executor.capacity(), 8);
  const LaunchId id = executor.launch(request("small1", {"ok"}));
  EXPECT_FALSE(executor.external_id(id).empty()) << "unpacked jobs are submitted in launch()";
  EXPECT_EQ(executor.submissions(), 1u);
  EXPECT_EQ(executor.active(), 1u);
  Collected got;
  collect(executor, got, 1, 60s);
  ASSERT_EQ(got.exited.size(), 1u);
  const ExecutorEvent& exited = got.exited[0];
  EXPECT_EQ(exited.exit_code, 0) << exited.reason;
  EXPECT_FALSE(exited.signal.has_value());
  ASSERT_EQ(got.started.size(), 1u);
  EXPECT_FALSE(got.started[0].host.empty());
  EXPECT_GT(got.started[0].pid, 0);
  EXPECT_EQ(got.started[0].external_id, exited.external_id);
  EXPECT_EQ(event_names(got.lines[id]), "hello,progress,result");
  EXPECT_EQ(got.order[id].front(), "started");
  EXPECT_EQ(got.order[id].back(), "exited");
  EXPECT_EQ(executor.active(), 0u);
  const fs::path dir = root_ / "jobs" / "small1";
  for (const char* file : {"slurm.job_id", "slurm.started", "slurm.stdout", "slurm.exit_code",
                           "slurm-batch.sh", "slurm-job.sh"})
    EXPECT_TRUE(fs::exists(dir / file)) << file;
}

TEST_F(SlurmExecutorTest, PackedJobsShareOneArrayEachWithItsOwnFiles) {
  settings_.pack_max_seconds = 3600;
  SlurmExecutor executor(settings_);
  std::vector<LaunchId> ids;
  ids.reserve(3);
  for (int i = 0; i < 3; ++i)
    ids.push_back(executor.launch(request("packed" + std::to_string(i), {"ok"})));
  ids.push_back(executor.launch(request("packed-fails", {"fail"})));
  EXPECT_EQ(executor.submissions(), 0u) << "packed jobs wait for the next poll";
  Collected got;
  collect(executor, got, ids.size(), 90s);
  EXPECT_EQ(executor.submissions(), 1u) << "four small jobs, one sbatch";
  ASSERT_EQ(got.exited.size(), ids.size());
  std::string array_id;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const ExecutorEvent& exited = exited_of(got, ids[i]);
    const std::string base = exited.external_id.substr(0, exited.external_id.find('_'));
    if (array_id.empty()) array_id = base;
    EXPECT_EQ(base, array_id) << "same array";
    EXPECT_EQ(exited.external_id, array_id + "_" + std::to_string(i));
    if (i < 3) {
      EXPECT_EQ(exited.exit_code, 0) << exited.reason;
      EXPECT_EQ(event_names(got.lines[ids[i]]), "hello,progress,result");
    } else {
      EXPECT_EQ(exited.exit_code, 1);
      EXPECT_FALSE(exited.transient) << "a worker's own failure is not retried by Slurm policy";
      EXPECT_NE(exited.reason.find("worker exited with status 1"), std::string::npos)
          << exited.reason;
      EXPECT_EQ(event_names(got.lines[ids[i]]), "hello,error");
    }
  }
}

TEST_F(SlurmExecutorTest, PackedAllocationRunsSeveralJobsPerCoreInTurn) {
  settings_.pack_max_seconds = 3600;
  settings_.pack_mode = "allocation";
  settings_.pack_slots = 2;
  SlurmExecutor executor(settings_);
  // Lane 0 runs jobs 0, 2, 4; lane 1 runs 1, 3. Job 0 runs until terminated; job 4 is
  // withdrawn before its lane reaches it.
  std::vector<LaunchId> ids;
  ids.push_back(executor.launch(request("alloc-long", {"sleep", "120"})));
  for (int i = 1; i <= 3; ++i)
    ids.push_back(executor.launch(request("alloc" + std::to_string(i), {"ok"})));
  ids.push_back(executor.launch(request("alloc-withdrawn", {"ok"})));
  Collected got;
  collect(executor, got, 2, 60s);  // jobs 1 and 3 on lane 1
  EXPECT_EQ(executor.submissions(), 1u);
  executor.terminate(ids[4]);
  executor.terminate(ids[0]);
  collect(executor, got, ids.size(), 60s);
  ASSERT_EQ(got.exited.size(), ids.size());
  const std::string allocation = exited_of(got, ids[0]).external_id;
  for (const auto id : ids) EXPECT_EQ(exited_of(got, id).external_id, allocation);
  EXPECT_EQ(exited_of(got, ids[0]).exit_code, kExitCheckpointed) << exited_of(got, ids[0]).reason;
  EXPECT_NE(exited_of(got, ids[0]).reason.find("terminated on request"), std::string::npos);
  for (int i = 1; i <= 3; ++i) {
    EXPECT_EQ(exited_of(got, ids[i]).exit_code, 0) << exited_of(got, ids[i]).reason;
    EXPECT_EQ(event_names(got.lines[ids[i]]), "hello,progress,result");
  }
  EXPECT_NE(exited_of(got, ids[4]).reason.find("withdrawn"), std::string::npos)
      << exited_of(got, ids[4]).reason;
  EXPECT_TRUE(got.lines[ids[4]].empty()) << "a withdrawn job never runs";
}

TEST_F(SlurmExecutorTest, ScancelOfARunningJobIsCancelledAndRetryable) {
  settings_.pack_max_seconds = 0;
  SlurmExecutor executor(settings_);
  const LaunchId id = executor.launch(request("cancelled", {"sleep", "120"}));
  Collected got;
  wait_started(executor, got, 1);
  // As a user (or an admin) would: scancel from outside the orchestrator.
  ASSERT_EQ(std::system(("scancel " + executor.external_id(id)).c_str()), 0);
  collect(executor, got, 1, 60s);
  ASSERT_EQ(got.exited.size(), 1u);
  const ExecutorEvent& exited = got.exited[0];
  EXPECT_TRUE(exited.transient);
  EXPECT_NE(exited.reason.find("Slurm CANCELLED"), std::string::npos) << exited.reason;
}

TEST_F(SlurmExecutorTest, TerminateAsksTheWorkerToCheckpoint) {
  settings_.pack_max_seconds = 3600;
  SlurmExecutor executor(settings_);
  const LaunchId id = executor.launch(request("terminated", {"sleep", "120"}));
  Collected got;
  wait_started(executor, got, 1);
  executor.terminate(id);
  collect(executor, got, 1, 60s);
  ASSERT_EQ(got.exited.size(), 1u);
  const ExecutorEvent& exited = got.exited[0];
  EXPECT_EQ(exited.exit_code, kExitCheckpointed) << exited.reason;
  EXPECT_TRUE(exited.transient);
  EXPECT_NE(exited.reason.find("terminated on request"), std::string::npos) << exited.reason;
  const auto names = event_names(got.lines[id]);
  EXPECT_EQ(names.substr(names.rfind(',') + 1), "checkpoint") << names;
}

TEST_F(SlurmExecutorTest, TimeLimitSignalsTheWorkerToCheckpointForResume) {
  // One minute is Slurm's smallest limit; SIGTERM comes checkpoint_signal_lead_s before it
  // (Slurm may send it up to a minute early), so this test takes up to about a minute.
  settings_.pack_max_seconds = 0;
  settings_.size_classes = {SlurmSizeClass{1000000, "00:01:00", 1, 1}};
  SlurmExecutor executor(settings_);
  const LaunchId id = executor.launch(request("overtime", {"sleep", "170"}));
  Collected got;
  collect(executor, got, 1, 150s);
  ASSERT_EQ(got.exited.size(), 1u);
  const ExecutorEvent& exited = got.exited[0];
  EXPECT_EQ(exited.exit_code, kExitCheckpointed) << exited.reason;
  EXPECT_TRUE(exited.transient);
  EXPECT_NE(exited.reason.find("Slurm time limit 00:01:00 near: SIGTERM, worker checkpointed"),
            std::string::npos)
      << exited.reason;
  const auto names = event_names(got.lines[id]);
  EXPECT_EQ(names.substr(names.rfind(',') + 1), "checkpoint") << names;
  EXPECT_TRUE(fs::exists(root_ / "jobs" / "overtime" / "restart.ckpt"));

  // The resumed attempt: the same job directory, the previous attempt's files kept aside.
  auto again = request("overtime", {"ok"});
  again.resume = true;
  const LaunchId resumed = executor.launch(again);
  EXPECT_TRUE(fs::exists(root_ / "jobs" / "overtime" / "slurm-previous" / "slurm.stdout"));
  Collected second;
  collect(executor, second, 1, 60s);
  ASSERT_EQ(second.exited.size(), 1u);
  EXPECT_EQ(second.exited[0].exit_code, 0);
  ASSERT_FALSE(second.lines[resumed].empty());
  EXPECT_NE(second.lines[resumed][0].find("\"resumed\":true"), std::string::npos);
}

TEST_F(SlurmExecutorTest, RestartedOrchestratorAdoptsWithoutResubmitting) {
  settings_.pack_max_seconds = 3600;
  std::string running_id, finished_id;
  std::uint64_t offset = 0;
  {
    SlurmExecutor first(settings_);
    const LaunchId running = first.launch(request("adopt-running", {"sleep", "6"}));
    const LaunchId finished = first.launch(request("adopt-finished", {"ok"}));
    Collected got;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (first.external_id(finished).empty() && std::chrono::steady_clock::now() < deadline)
      for (auto& event : first.poll(100ms))  // sends the pack after pack_wait_s
        if (event.kind == ExecutorEvent::Kind::started) got.started.push_back(event);
    running_id = first.external_id(running);
    finished_id = first.external_id(finished);
    ASSERT_FALSE(running_id.empty() || finished_id.empty());
    wait_started(first, got, 2);
    offset = first.stdout_offset(running);
    EXPECT_GT(offset, 0u) << "some lines were read before the 'crash'";
    // Launched, but the orchestrator dies before the next poll would have sent its pack.
    (void)first.launch(request("adopt-never-submitted", {"ok"}));
    // The orchestrator dies here: the executor goes away without touching its jobs.
  }
  SlurmExecutor second(settings_);
  const auto running =
      second.adopt("adopt-running", running_id, root_ / "jobs" / "adopt-running", offset);
  const auto finished = second.adopt("adopt-finished", "", root_ / "jobs" / "adopt-finished", 0);
  const auto never =
      second.adopt("adopt-never-submitted", "", root_ / "jobs" / "adopt-never-submitted", 0);
  ASSERT_TRUE(running && finished);
  EXPECT_FALSE(never.has_value()) << "no submission recorded: the runner launches it again";
  // The runner reaches adopt() through the Executor interface.
  Executor& as_executor = second;
  EXPECT_EQ(
      as_executor
          .reattach({"adopt-never-submitted", root_ / "jobs" / "adopt-never-submitted", "", 0})
          .kind,
      Reattachment::Kind::never_started);
  EXPECT_EQ(second.external_id(*finished), finished_id) << "found through slurm.job_id";
  EXPECT_EQ(second.active(), 2u);
  Collected got;
  collect(second, got, 2, 60s);
  EXPECT_EQ(second.submissions(), 0u) << "adopting never submits";
  ASSERT_EQ(got.exited.size(), 2u);
  EXPECT_EQ(exited_of(got, *running).exit_code, 0) << exited_of(got, *running).reason;
  EXPECT_EQ(exited_of(got, *finished).exit_code, 0) << exited_of(got, *finished).reason;
  // Lines before the offset are not repeated; the rest arrive, ending with the result.
  const auto names = event_names(got.lines[*running]);
  EXPECT_EQ(names.find("hello"), std::string::npos) << names;
  EXPECT_EQ(names.substr(names.rfind(',') + 1), "result") << names;
  EXPECT_EQ(event_names(got.lines[*finished]), "hello,progress,result");
  EXPECT_EQ(std::system(("test $(squeue -h -r -t all -j " +
                         running_id.substr(0, running_id.find('_')) + " | wc -l) -eq 2")
                            .c_str()),
            0)
      << "one array, nothing resubmitted";
}

TEST_F(SlurmExecutorTest, AdoptFindsAJobWhoseIdWasNeverWritten) {
  // The orchestrator died while sbatch ran: slurm.job_id still says "submitting NAME INDEX".
  settings_.pack_max_seconds = 0;
  std::string slurm_id, job_name;
  const fs::path dir = root_ / "jobs" / "died-in-sbatch";
  {
    SlurmExecutor first(settings_);
    const LaunchId id = first.launch(request("died-in-sbatch", {"sleep", "3"}));
    slurm_id = first.external_id(id);
    std::ifstream script(dir / "slurm-batch.sh");
    for (std::string line; std::getline(script, line);)
      if (line.rfind("#SBATCH --job-name=", 0) == 0) job_name = line.substr(19);
  }
  ASSERT_FALSE(job_name.empty());
  std::ofstream(dir / "slurm.job_id") << "submitting " << job_name << " -1\n";
  const fs::path never = root_ / "jobs" / "never-accepted";
  fs::create_directories(never);
  std::ofstream(never / "slurm.job_id") << "submitting rheo-never-accepted.1 -1\n";

  SlurmExecutor second(settings_);
  EXPECT_FALSE(second.adopt("never-accepted", "", never).has_value());
  const auto adopted = second.adopt("died-in-sbatch", "", dir);
  ASSERT_TRUE(adopted.has_value());
  EXPECT_EQ(second.external_id(*adopted), slurm_id);
  Collected got;
  collect(second, got, 1, 60s);
  ASSERT_EQ(got.exited.size(), 1u);
  EXPECT_EQ(got.exited[0].exit_code, 0) << got.exited[0].reason;
  EXPECT_EQ(second.submissions(), 0u);
}

TEST_F(SlurmExecutorTest, SbatchRefusalThrowsWithSlurmsWords) {
  settings_.pack_max_seconds = 0;
  settings_.partition = "no-such-partition";
  settings_.max_queued_cores = 4;  // sinfo would fail for the partition
  SlurmExecutor executor(settings_);
  try {
    executor.launch(request("refused", {"ok"}));
    FAIL() << "sbatch accepted a job for a partition that does not exist";
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("sbatch"), std::string::npos) << message;
    EXPECT_NE(message.find("partition"), std::string::npos) << message;
  }
  EXPECT_EQ(executor.active(), 0u);
}

// The real worker (LAMMPS) under Slurm with 2 MPI ranks: checks that the MPI launcher and the
// worker agree (one MPI world in which only rank 0 speaks). RHEO_WORKER overrides the worker.
TEST_F(SlurmExecutorTest, RealWorkerRunsWithTwoMpiRanks) {
  const char* worker = std::getenv("RHEO_WORKER");
  if (worker == nullptr) worker = RHEO_REAL_WORKER;
  ASSERT_TRUE(fs::exists(worker)) << worker << ": no such worker";
  JobSpec spec;
  spec.job_id = "mpi2";
  spec.N = 200;
  spec.P = 1e-3;
  spec.mu_ext = 0.3;
  spec.seed = 7;
  spec.mpi_ranks = 2;
  spec.run.min_steps = 1000;
  spec.run.max_steps = 3000;
  spec.run.checkpoint_interval = 0;
  spec.job_dir = root_ / "jobs" / "mpi2";
  fs::create_directories(spec.job_dir);
  std::ofstream(spec.job_dir / "JOB.json") << to_json(spec).dump(2);
  settings_.pack_max_seconds = 0;
  settings_.size_classes = {SlurmSizeClass{1000000, "00:05:00", 2, 2}};
  // The default launcher is srun; RHEO_MPI_LAUNCHER="mpirun -np {ranks}" tries another.
  if (const char* launcher = std::getenv("RHEO_MPI_LAUNCHER")) {
    settings_.mpi_launcher.clear();
    std::istringstream words(launcher);
    for (std::string word; words >> word;) settings_.mpi_launcher.push_back(word);
  }
  SlurmExecutor executor(settings_);
  LaunchRequest r;
  r.job_id = spec.job_id;
  r.job_dir = spec.job_dir;
  r.argv = {worker, "--job", (spec.job_dir / "JOB.json").string()};
  r.cores = 2;
  r.N = spec.N;
  r.ranks = spec.mpi_ranks;
  const LaunchId id = executor.launch(r);
  Collected got;
  collect(executor, got, 1, 240s);
  ASSERT_EQ(got.exited.size(), 1u);
  const auto names = event_names(got.lines[id]);
  EXPECT_EQ(names.find("hello"), 0u) << names;
  EXPECT_EQ(names.find("hello", 1), std::string::npos) << "only rank 0 speaks: " << names;
  const std::string last = names.substr(names.rfind(',') + 1);
  if (last == "result")
    EXPECT_EQ(got.exited[0].exit_code, 0) << got.exited[0].reason;
  else
    EXPECT_EQ(last, "error") << names << " / " << got.exited[0].reason;
  EXPECT_EQ(
      std::system(
          ("grep -q 'ntasks=2' '" + (spec.job_dir / "slurm-batch.sh").string() + "'").c_str()),
      0);
}

}  // namespace
}  // namespace rheo

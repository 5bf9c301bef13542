#include "leftover_workers.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <map>
#include <thread>
#include <vector>

#include "rheo/runner.hpp"
#include "rheo/util/processes.hpp"

namespace rheo::run_detail {

namespace {

/// Processes (not zombies) whose argv holds JOB_FILE as an argument: workers of that job.
std::vector<pid_t> workers_of(const std::set<std::string>& job_files,
                              std::map<pid_t, std::string>* which) {
  std::vector<pid_t> pids;
  for (const pid_t pid : util::list_processes()) {
    if (pid == ::getpid()) continue;
    const auto argv = util::process_argv(pid);
    for (std::size_t i = 1; i < argv.size(); ++i) {
      if (job_files.count(argv[i]) && util::process_running(pid)) {
        pids.push_back(pid);
        if (which) (*which)[pid] = argv[i];
        break;
      }
    }
  }
  return pids;
}

/// A live `rheosweep` (a process running this executable, not this process) that PID descends
/// from (through mpirun and the like): the orchestrator that owns the worker. 0 if none.
pid_t owning_orchestrator(pid_t pid) {
  for (pid_t p = util::parent_process(pid), hops = 0; p > 1 && hops < 64;
       p = util::parent_process(p), ++hops) {
    if (p == ::getpid()) return 0;
    if (util::runs_this_executable(p)) return p;
  }
  return 0;
}

}  // namespace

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
    std::erase_if(pids, [](pid_t pid) { return !util::process_running(pid); });
    if (pids.empty()) break;
    if (std::chrono::steady_clock::now() > deadline) {
      throw RunError("leftover worker pid " + std::to_string(pids.front()) +
                     " does not die; stop it and run again");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace rheo::run_detail

#include "leftover_workers.hpp"

#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "rheo/runner.hpp"

namespace rheo::run_detail {
namespace fs = std::filesystem;

namespace {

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
    std::erase_if(pids, [](pid_t pid) { return !process_running(pid); });
    if (pids.empty()) break;
    if (std::chrono::steady_clock::now() > deadline) {
      throw RunError("leftover worker pid " + std::to_string(pids.front()) +
                     " does not die; stop it and run again");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace rheo::run_detail

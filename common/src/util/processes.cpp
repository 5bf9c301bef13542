#include "rheo/util/processes.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace rheo::util {
namespace {

/// The fields of /proc/PID/stat after the command name, whose ')' ends the last one that may
/// hold spaces: "S 1234 ..." (state, parent, ...). Empty when PID is gone.
std::string stat_fields(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return {};
  const auto close = line.rfind(')');
  if (close == std::string::npos || close + 2 > line.size()) return {};
  return line.substr(close + 2);
}

}  // namespace

std::vector<pid_t> list_processes() {
  std::vector<pid_t> pids;
  std::error_code error;
  for (std::filesystem::directory_iterator it("/proc", error), end; !error && it != end;
       it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name.size() > 9 ||
        name.find_first_not_of("0123456789") != std::string::npos)
      continue;
    pids.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return pids;
}

std::vector<std::string> process_argv(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline", std::ios::binary);
  std::vector<std::string> argv;
  for (std::string arg; std::getline(in, arg, '\0');) argv.push_back(arg);
  return argv;
}

bool process_running(pid_t pid) {
  const std::string fields = stat_fields(pid);
  return !fields.empty() && fields[0] != 'Z';
}

pid_t parent_process(pid_t pid) {
  std::istringstream fields(stat_fields(pid));
  std::string state;
  long parent = 0;
  if (!(fields >> state >> parent)) return 0;
  return static_cast<pid_t>(parent);
}

std::optional<uid_t> process_owner(pid_t pid) {
  struct stat info {};
  if (::stat(("/proc/" + std::to_string(pid)).c_str(), &info) != 0) return std::nullopt;
  return info.st_uid;
}

bool runs_this_executable(pid_t pid) {
  struct stat self {};
  struct stat other {};
  if (::stat("/proc/self/exe", &self) != 0) return false;
  if (::stat(("/proc/" + std::to_string(pid) + "/exe").c_str(), &other) != 0) return false;
  return other.st_dev == self.st_dev && other.st_ino == self.st_ino && process_running(pid);
}

}  // namespace rheo::util

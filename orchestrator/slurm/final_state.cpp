// The final state of a job squeue no longer lists: scontrol, then the jobcomp/filetxt log,
// then sacct (each may be missing on a cluster).
#include <fstream>
#include <sstream>

#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

void SlurmExecutor::Impl::look_up_finished_state(Launch& launch) {
  {
    const std::vector<std::string> argv{settings.scontrol, "-o", "show", "job", launch.external_id};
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

std::optional<std::string> SlurmExecutor::Impl::find_jobcomp_record(
    const std::string& external_id) {
  resolve_jobcomp();
  if (!jobcomp_file) return std::nullopt;
  std::ifstream in(*jobcomp_file);
  std::string line;
  std::optional<std::string> found;
  const auto underscore = external_id.find('_');
  while (std::getline(in, line)) {
    const bool match =
        underscore == std::string::npos
            ? field_value(line, "JobId") == external_id && field_value(line, "ArrayTaskId").empty()
            : field_value(line, "ArrayJobId") == external_id.substr(0, underscore) &&
                  field_value(line, "ArrayTaskId") == external_id.substr(underscore + 1);
    if (match) found = line;  // the last record wins
  }
  return found;
}

void SlurmExecutor::Impl::resolve_jobcomp() {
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

std::string SlurmExecutor::Impl::find_jobcomp_job_by_name(const std::string& name) {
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

}  // namespace rheo

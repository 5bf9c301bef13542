// Re-attaching to the Slurm jobs of an orchestrator that died: slurm.job_id, or a submission it
// left half done ("submitting NAME INDEX"), looked up by the job's unique name.
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <thread>

#include "rheo/util/atomic_file.hpp"
#include "rheo/util/processes.hpp"
#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

namespace {

/// How long adopt() waits for an sbatch that an earlier orchestrator left running.
constexpr auto kOrphanSbatchWait = std::chrono::seconds(120);

/// Whether a process of this user still runs `sbatch --parsable SCRIPT` for a script naming
/// job NAME ("#SBATCH --job-name=NAME"): an sbatch started by an orchestrator that died while
/// it ran. sbatch outlives its parent and may still get the job accepted (a busy controller
/// makes it retry for minutes). Only this host's processes are seen.
bool sbatch_still_submitting(const std::string& name) {
  const std::string wanted = "#SBATCH --job-name=" + name + "\n";
  for (const pid_t pid : util::list_processes()) {
    if (util::process_owner(pid) != ::getuid()) continue;
    const std::vector<std::string> argv = util::process_argv(pid);
    if (std::find(argv.begin(), argv.end(), "--parsable") == argv.end()) continue;
    for (const auto& arg : argv) {
      if (arg.size() < 4 || arg.compare(arg.size() - 3, 3, ".sh") != 0) continue;
      const auto script = read_small_file(arg);
      if (script && script->find(wanted) != std::string::npos) return true;
    }
  }
  return false;
}

}  // namespace

std::string SlurmExecutor::Impl::resolve_recorded_id(const fs::path& job_dir,
                                                     const std::string& recorded) {
  std::istringstream fields(recorded);
  std::string mark, name;
  long index = -1;
  fields >> mark >> name >> index;
  if (mark != kSubmittingMark) return recorded;
  // Looking the name up while that sbatch still runs would miss the job it is about to get
  // accepted, and the job would be submitted a second time.
  if (sbatch_still_submitting(name)) {
    spdlog::info(
        "slurm: {} is still being submitted by an earlier orchestrator's sbatch; "
        "waiting for it",
        name);
    const auto give_up = Clock::now() + kOrphanSbatchWait;
    while (sbatch_still_submitting(name) && Clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::string base;
  const std::vector<std::string> argv{
      settings.squeue, "-h", "-t", "all", "-u", user, "-n", name, "-o", "%A"};
  const auto result = run_command(argv);
  if (result.ok()) base = first_line(result.out);
  if (base.empty()) base = find_jobcomp_job_by_name(name);
  std::string resolved;
  if (!base.empty()) {
    resolved = index >= 0 ? base + "_" + std::to_string(index) : base;
  } else if (const auto started = read_small_file(job_dir / kStartedFile)) {
    std::istringstream marker(*started);
    marker >> resolved;
  }
  if (!resolved.empty()) util::write_file_atomically(job_dir / kJobIdFile, resolved + "\n");
  return resolved;
}

Reattachment SlurmExecutor::reattach(const ReattachRequest& request) {
  Reattachment out;
  const auto id =
      adopt(request.job_id, request.external_id, request.job_dir, request.stdout_offset);
  if (!id) {
    out.kind = Reattachment::Kind::never_started;
    return out;
  }
  out.kind = Reattachment::Kind::attached;
  out.id = *id;
  out.description = "Slurm job " + external_id(*id);
  return out;
}

std::optional<LaunchId> SlurmExecutor::adopt(const std::string& job_id,
                                             const std::string& external_id,
                                             const fs::path& job_dir, std::uint64_t stdout_offset) {
  auto& impl = *impl_;
  const fs::path dir = fs::absolute(job_dir);
  std::string slurm_id = external_id;
  if (const auto recorded = read_small_file(dir / kJobIdFile)) {
    const std::string from_file = impl.resolve_recorded_id(dir, trim(*recorded));
    if (!from_file.empty() && from_file != slurm_id) {
      if (!slurm_id.empty())
        spdlog::warn(
            "slurm: job {}: the database says Slurm job {}, {} says {}; following the "
            "job directory",
            job_id, slurm_id, (dir / kJobIdFile).string(), from_file);
      slurm_id = from_file;
    }
  }
  if (slurm_id.empty()) return std::nullopt;
  const auto [first, last] = impl.by_external_id.equal_range(slurm_id);
  for (auto it = first; it != last; ++it)
    if (impl.launches.at(it->second).job_dir == dir) return it->second;
  Impl::Launch launch;
  launch.id = impl.next_id++;
  launch.job_id = job_id;
  launch.job_dir = dir;
  launch.external_id = slurm_id;
  launch.submitted = true;
  launch.submitted_at = Clock::time_point{};  // any later snapshot tells whether Slurm knows it
  launch.offset = stdout_offset;
  launch.time_limit = "unknown";
  // Jobs of a packed allocation share its id and have no batch script of their own.
  launch.in_allocation = slurm_id.find('_') == std::string::npos && !fs::exists(dir / kBatchFile);
  const LaunchId id = launch.id;
  impl.by_external_id.emplace(slurm_id, id);
  impl.launches.emplace(id, std::move(launch));
  impl.queue_refresh_wanted = true;
  return id;
}

}  // namespace rheo

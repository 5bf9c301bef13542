// Preparing and submitting Slurm jobs: one batch job per job, or packed into job arrays or
// shared allocations (pack_mode); slurm.job_id records the submission.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "batch_scripts.hpp"
#include "rheo/util/atomic_file.hpp"
#include "rheo/util/substitute.hpp"
#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

void SlurmExecutor::Impl::move_previous_attempt(const fs::path& job_dir) {
  const fs::path previous = job_dir / kPreviousDir;
  std::vector<fs::path> files;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(job_dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("slurm.", 0) == 0 || name.rfind("slurm-", 0) == 0)
      if (name != kPreviousDir) files.push_back(entry.path());
  }
  if (files.empty()) return;
  fs::remove_all(previous);
  fs::create_directories(previous);
  for (const auto& file : files) fs::rename(file, previous / file.filename());
}

std::vector<std::string> SlurmExecutor::Impl::launcher_prefix(int ranks, int cores) const {
  if (ranks <= 1) return {};
  return util::substitute_all(settings.mpi_launcher,
                              {{"{ranks}", std::to_string(ranks)},
                               {"{cores_per_rank}", std::to_string(std::max(1, cores / ranks))}});
}

std::string SlurmExecutor::Impl::sbatch(const fs::path& script, bool& transient) {
  const std::vector<std::string> argv{settings.sbatch, "--parsable", script.string()};
  const auto result = run_command(argv);
  ++submission_count;
  std::string id = first_line(result.out.substr(0, result.out.find(';')));
  if (!result.ok() || id.empty()) {
    const std::string message = command_error(argv, result);
    transient = is_transient_sbatch_error(message);
    throw std::runtime_error(message);
  }
  return id;
}

void SlurmExecutor::Impl::mark_submitted(Launch& launch, const std::string& external_id) {
  launch.external_id = external_id;
  launch.submitted = true;
  launch.submitted_at = Clock::now();
  by_external_id.emplace(external_id, launch.id);
  util::write_file_atomically(launch.job_dir / kJobIdFile, external_id + "\n");
}

void SlurmExecutor::Impl::mark_submitting(const Launch& launch, const std::string& name,
                                          long index) {
  util::write_file_atomically(
      launch.job_dir / kJobIdFile,
      std::string(kSubmittingMark) + " " + name + " " + std::to_string(index) + "\n");
}

void SlurmExecutor::Impl::submit_single(Launch& launch, int ranks, int cores) {
  const std::string name =
      settings.job_name_prefix + launch.job_id + "." + std::to_string(++array_sequence);
  const fs::path script = launch.job_dir / kBatchFile;
  util::write_file_atomically(
      script, single_batch_script(sbatch_header(name, launch.time_limit, ranks, cores,
                                                launch.job_dir / "slurm-%j.log", launch.job_dir),
                                  launch.job_dir / kWrapperFile));
  bool transient = false;
  mark_submitting(launch, name, -1);
  try {
    mark_submitted(launch, sbatch(script, transient));
  } catch (const std::runtime_error&) {
    std::error_code ignored;
    fs::remove(launch.job_dir / kJobIdFile, ignored);
    throw;
  }
}

fs::path SlurmExecutor::Impl::submissions_dir_for(const Launch& first) const {
  if (!settings.submissions_dir.empty()) return settings.submissions_dir;
  return first.job_dir.parent_path() / "slurm";
}

void SlurmExecutor::Impl::flush_packs() {
  const auto now = Clock::now();
  const auto wait = std::chrono::duration<double>(settings.pack_wait_s);
  const bool allocation = settings.pack_mode == "allocation";
  for (auto pack = pending_packs.begin(); pack != pending_packs.end();) {
    const std::size_t class_index = pack->first;
    std::vector<LaunchId> live;
    for (const auto id : pack->second.ids)
      if (launches.count(id) != 0 && !launches.at(id).dropped) live.push_back(id);
    if (live.empty()) {
      pack = pending_packs.erase(pack);
      continue;
    }
    const std::size_t chunk = allocation ? allocation_capacity(live) : settings.max_array_size;
    if (now - pack->second.since < wait && live.size() < chunk) {
      ++pack;  // more launches may join it
      continue;
    }
    for (std::size_t begin = 0; begin < live.size(); begin += chunk) {
      const std::size_t end = std::min(live.size(), begin + chunk);
      const std::vector<LaunchId> part(live.begin() + static_cast<long>(begin),
                                       live.begin() + static_cast<long>(end));
      if (allocation)
        submit_allocation(part);
      else
        submit_array(class_index, part);
    }
    pack = pending_packs.erase(pack);
  }
}

void SlurmExecutor::Impl::submit_array(std::size_t class_index, const std::vector<LaunchId>& ids) {
  Launch& first = launches.at(ids.front());
  const fs::path dir = submissions_dir_for(first);
  const std::string stem = "array-" + std::to_string(++array_sequence);
  try {
    fs::create_directories(dir);
    std::vector<fs::path> job_dirs;
    job_dirs.reserve(ids.size());
    for (const auto id : ids) job_dirs.push_back(launches.at(id).job_dir);
    util::write_file_atomically(dir / (stem + ".dirs"), manifest_text(job_dirs));
    const std::string name = settings.job_name_prefix + "pack." + std::to_string(array_sequence);
    const std::string script = array_batch_script(
        sbatch_header(name, first.time_limit, 1, 1, dir / (stem + "-%a.log"), dir), ids.size(),
        dir / (stem + ".dirs"));
    util::write_file_atomically(dir / (stem + ".sh"), script);
    bool transient = false;
    for (std::size_t i = 0; i < ids.size(); ++i)
      mark_submitting(launches.at(ids[i]), name, static_cast<long>(i));
    try {
      const std::string array_id = sbatch(dir / (stem + ".sh"), transient);
      for (std::size_t i = 0; i < ids.size(); ++i)
        mark_submitted(launches.at(ids[i]), array_id + "_" + std::to_string(i));
      spdlog::debug("slurm: array {} ({} jobs, size class {})", array_id, ids.size(), class_index);
    } catch (const std::runtime_error& error) {
      fail_unsubmitted(ids, error.what(), transient);
    }
  } catch (const fs::filesystem_error& error) {
    fail_unsubmitted(ids, error.what(), false);
  } catch (const std::runtime_error& error) {
    fail_unsubmitted(ids, error.what(), false);
  }
}

std::size_t SlurmExecutor::Impl::allocation_capacity(const std::vector<LaunchId>& ids) const {
  const auto limit = parse_slurm_time(launches.at(ids.front()).time_limit).count();
  const auto per_lane =
      std::max<std::int64_t>(1, settings.pack_max_seconds / std::max<std::int64_t>(1, limit));
  return static_cast<std::size_t>(settings.pack_slots) * static_cast<std::size_t>(per_lane);
}

void SlurmExecutor::Impl::submit_allocation(const std::vector<LaunchId>& ids) {
  Launch& first = launches.at(ids.front());
  const fs::path dir = submissions_dir_for(first);
  const std::string stem = "alloc-" + std::to_string(++array_sequence);
  const std::size_t slots = std::min(ids.size(), static_cast<std::size_t>(settings.pack_slots));
  const auto per_lane = (ids.size() + slots - 1) / slots;
  const auto limit = std::chrono::seconds(parse_slurm_time(first.time_limit).count() *
                                          static_cast<std::int64_t>(per_lane));
  const std::string time_limit = format_slurm_time(limit);
  try {
    fs::create_directories(dir);
    std::vector<fs::path> job_dirs;
    job_dirs.reserve(ids.size());
    for (const auto id : ids) job_dirs.push_back(launches.at(id).job_dir);
    util::write_file_atomically(dir / (stem + ".dirs"), manifest_text(job_dirs));
    const std::string name = settings.job_name_prefix + "alloc." + std::to_string(array_sequence);
    const std::string script =
        allocation_batch_script(sbatch_header(name, time_limit, static_cast<int>(slots),
                                              static_cast<int>(slots), dir / (stem + ".log"), dir),
                                slots, dir / (stem + ".dirs"));
    util::write_file_atomically(dir / (stem + ".sh"), script);
    bool transient = false;
    for (const auto id : ids) mark_submitting(launches.at(id), name, -1);
    try {
      const std::string allocation_id = sbatch(dir / (stem + ".sh"), transient);
      for (const auto id : ids) {
        Launch& launch = launches.at(id);
        launch.in_allocation = true;
        launch.time_limit = time_limit;
        mark_submitted(launch, allocation_id);
      }
    } catch (const std::runtime_error& error) {
      fail_unsubmitted(ids, error.what(), transient);
    }
  } catch (const std::runtime_error& error) {
    fail_unsubmitted(ids, error.what(), false);
  }
}

void SlurmExecutor::Impl::fail_unsubmitted(const std::vector<LaunchId>& ids,
                                           const std::string& message, bool transient) {
  for (const auto id : ids) {
    Launch& launch = launches.at(id);
    if (launch.submitted) continue;
    std::error_code ignored;
    fs::remove(launch.job_dir / kJobIdFile, ignored);
    launch.submit_error = message;
    launch.submit_error_transient = transient;
  }
}

}  // namespace rheo

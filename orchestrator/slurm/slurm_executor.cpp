// SlurmExecutor: sbatch submissions (single jobs and packed job arrays), file-based tracking
// of each job directory, squeue/scontrol/jobcomp/sacct for the Slurm side. See
// rheo/slurm_executor.hpp for the contract, docs/slurm.md for users, and slurm_impl.hpp for
// which file holds which part.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "rheo/util/atomic_file.hpp"
#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

SlurmExecutor::Impl::Impl(SlurmSettings s) : settings(std::move(s)) {
  std::sort(settings.size_classes.begin(), settings.size_classes.end(),
            [](const auto& a, const auto& b) { return a.max_N < b.max_N; });
  if (settings.max_queued_cores > 0) {
    capacity_cores = settings.max_queued_cores;
  } else {
    capacity_cores = query_partition_cpus();
  }
  array_sequence =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count());
}

SlurmExecutor::Impl::Launch& SlurmExecutor::Impl::get(LaunchId id) {
  const auto found = launches.find(id);
  if (found == launches.end())
    throw std::invalid_argument("slurm executor: no active launch " + std::to_string(id));
  return found->second;
}

void SlurmExecutor::Impl::stop_in_allocation(Launch& launch, const std::string& signal) {
  std::error_code error;
  if (fs::create_directory(launch.job_dir / kClaimDir, error)) {
    launch.dropped = true;
    launch.dropped_reason = "withdrawn from its packed allocation before it started";
    return;
  }
  util::write_file_atomically(launch.job_dir / kCancelFile, signal + "\n");
}

void SlurmExecutor::Impl::scancel(const Launch& launch, const std::vector<std::string>& options) {
  std::vector<std::string> argv{settings.scancel};
  argv.insert(argv.end(), options.begin(), options.end());
  argv.push_back(launch.external_id);
  const auto result = run_command(argv);
  if (!result.ok()) spdlog::warn("slurm: {}", command_error(argv, result));
  queue_refresh_wanted = true;
}

SlurmExecutor::SlurmExecutor(SlurmSettings settings)
    : impl_(std::make_unique<Impl>(std::move(settings))) {}

SlurmExecutor::~SlurmExecutor() = default;

int SlurmExecutor::capacity() const {
  return impl_->capacity_cores;
}

ExecutorCapabilities SlurmExecutor::capabilities() const {
  return {.enforces_time_limit = true, .launches_mpi_ranks = true};
}

int SlurmExecutor::cores_for(std::int64_t N, int ranks) const {
  if (impl_->settings.size_classes.empty()) return std::max(1, ranks);
  return std::max(1, impl_->settings.size_class_for(N).cores);
}

LaunchId SlurmExecutor::launch(const LaunchRequest& request) {
  auto& impl = *impl_;
  if (request.argv.empty())
    throw std::runtime_error("slurm executor: job " + request.job_id + ": empty argv");
  if (request.job_dir.string().find('\n') != std::string::npos)
    throw std::runtime_error("slurm executor: job " + request.job_id +
                             ": job directory name contains a newline");
  const fs::path job_dir = fs::absolute(request.job_dir);
  const int spec_ranks = std::max(1, request.ranks);
  Impl::Launch launch;
  launch.id = impl.next_id++;
  launch.job_id = request.job_id;
  launch.job_dir = job_dir;
  std::size_t class_index = 0;
  SlurmSizeClass size_class{0, "01:00:00", std::max(spec_ranks, request.cores), spec_ranks};
  if (!impl.settings.size_classes.empty()) {
    const auto& chosen = impl.settings.size_class_for(request.N);
    class_index = static_cast<std::size_t>(&chosen - impl.settings.size_classes.data());
    size_class = chosen;
  }
  // request.timeout is the scheduler's to enforce (its timeout is final; a Slurm time limit
  // means checkpoint and resume), so it does not shorten the class's limit.
  const auto limit = parse_slurm_time(size_class.time_limit);
  launch.time_limit = format_slurm_time(limit);
  launch.size_class = class_index;
  const int ranks = size_class.mpi_ranks;
  const int cores = std::max(size_class.cores, ranks);
  launch.packed = impl.settings.pack_max_seconds > 0 && ranks == 1 && cores == 1 &&
                  limit.count() <= impl.settings.pack_max_seconds;

  Impl::move_previous_attempt(job_dir);
  std::vector<std::string> command = impl.launcher_prefix(ranks, cores);
  command.insert(command.end(), request.argv.begin(), request.argv.end());
  Impl::write_wrapper(launch, command);

  const LaunchId id = launch.id;
  auto& stored = impl.launches.emplace(id, std::move(launch)).first->second;
  if (stored.packed) {
    auto& pack = impl.pending_packs[class_index];
    if (pack.ids.empty()) pack.since = Clock::now();
    pack.ids.push_back(id);
    return id;
  }
  try {
    impl.submit_single(stored, ranks, cores);
  } catch (...) {
    impl.launches.erase(id);
    throw;
  }
  return id;
}

std::vector<ExecutorEvent> SlurmExecutor::poll(std::chrono::milliseconds timeout) {
  auto& impl = *impl_;
  const auto deadline = Clock::now() + timeout;
  std::vector<ExecutorEvent> events;
  while (true) {
    impl.flush_packs();
    const auto since_scan = Clock::now() - impl.last_scan;
    if (since_scan >= kScanInterval) impl.scan(events);
    const auto now = Clock::now();
    if (!events.empty() || now >= deadline) return events;
    const auto next_scan = impl.last_scan + kScanInterval;
    std::this_thread::sleep_until(std::min(deadline, next_scan));
  }
}

void SlurmExecutor::terminate(LaunchId id) {
  auto& launch = impl_->get(id);
  launch.terminate_requested = true;
  if (!launch.submitted) {
    launch.dropped = true;
    return;
  }
  if (launch.in_allocation) {
    impl_->stop_in_allocation(launch, "TERM");
    return;
  }
  if (launch.started || launch.slurm_state == "RUNNING")
    impl_->scancel(launch, {"--batch", "--signal=TERM"});
  else
    impl_->scancel(launch, {});
}

void SlurmExecutor::kill(LaunchId id) {
  auto& launch = impl_->get(id);
  launch.kill_requested = true;
  if (!launch.submitted) {
    launch.dropped = true;
    return;
  }
  if (launch.in_allocation) {
    impl_->stop_in_allocation(launch, "KILL");
    return;
  }
  impl_->scancel(launch, {});
}

std::size_t SlurmExecutor::active() const {
  return impl_->launches.size();
}

std::string SlurmExecutor::external_id(LaunchId id) const {
  const auto found = impl_->launches.find(id);
  return found == impl_->launches.end() ? "" : found->second.external_id;
}

std::uint64_t SlurmExecutor::stdout_offset(LaunchId id) const {
  const auto found = impl_->launches.find(id);
  return found == impl_->launches.end() ? 0 : found->second.offset;
}

std::size_t SlurmExecutor::submissions() const {
  return impl_->submission_count;
}

std::unique_ptr<SlurmExecutor> make_slurm_executor(const SlurmSettings& settings) {
  return std::make_unique<SlurmExecutor>(settings);
}

}  // namespace rheo

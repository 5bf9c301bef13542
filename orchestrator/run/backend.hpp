#pragma once
// The executor `run --backend` asks for, with the campaign's settings for it.
#include <memory>

#include "rheo/campaign.hpp"
#include "rheo/executor.hpp"
#include "rheo/runner.hpp"

namespace rheo::run_detail {

/// The executor of a run and the campaign settings that go with it. What differs between
/// executors beyond this is asked of the executor (Executor::capabilities, cores_for).
struct Backend {
  std::unique_ptr<Executor> executor;
  /// The campaign's retry and timeout settings for this executor: backend.local for local
  /// processes; none for Slurm (its size classes carry the time limits).
  LocalSettings retry_settings;
};

/// The executor of OPTIONS.backend: local processes on CORES cores, or Slurm with the
/// campaign's backend.slurm settings (-j caps the queued cores). Throws RunError for another
/// name. The only place that chooses by the backend's name.
Backend make_backend(const RunOptions& options, const Campaign& campaign, int cores);

}  // namespace rheo::run_detail

#pragma once
// The executor `run --backend` asks for, with the campaign's settings for it.
#include <memory>
#include <optional>

#include "rheo/campaign.hpp"
#include "rheo/executor.hpp"
#include "rheo/runner.hpp"

namespace rheo::run_detail {

struct Backend {
  std::unique_ptr<Executor> executor;
  std::optional<SlurmSettings> settings;  ///< Slurm only
  bool slurm() const { return settings.has_value(); }
};

/// The executor of OPTIONS.backend: local processes on CORES cores, or Slurm with the
/// campaign's backend.slurm settings (-j caps the queued cores). Throws RunError for another
/// name.
Backend make_backend(const RunOptions& options, const Campaign& campaign, int cores);

}  // namespace rheo::run_detail

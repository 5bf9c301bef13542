#include "backend.hpp"

#include "rheo/local_executor.hpp"
#include "rheo/slurm_executor.hpp"

namespace rheo::run_detail {

Backend make_backend(const RunOptions& options, const Campaign& campaign, int cores) {
  Backend b;
  if (options.backend == kLocalExecutorName) {
    b.executor = std::make_unique<LocalExecutor>(cores);
    b.retry_settings = campaign.settings.local;
  } else if (options.backend == "slurm") {
    SlurmSettings settings = campaign.settings.slurm;
    if (options.cores > 0) settings.max_queued_cores = options.cores;
    b.executor = make_slurm_executor(settings);
  } else {
    throw RunError("unknown backend '" + options.backend + "' (expected local or slurm)");
  }
  return b;
}

}  // namespace rheo::run_detail

// The retry controls of a run and where its job directories live (rheo/runner.hpp).
#include "rheo/runner.hpp"

namespace rheo {
namespace fs = std::filesystem;

RunControls run_controls(const RunOptions& options, const LocalSettings& campaign_local) {
  RunControls controls;
  if (campaign_local.max_attempts) controls.max_attempts = *campaign_local.max_attempts;
  if (options.max_attempts) controls.max_attempts = *options.max_attempts;
  controls.timeout = options.timeout ? options.timeout : campaign_local.job_timeout;
  if (campaign_local.retry_backoff) controls.backoff_initial = *campaign_local.retry_backoff;
  if (options.backoff_initial) controls.backoff_initial = *options.backoff_initial;
  return controls;
}

fs::path jobs_root_for(const fs::path& db) {
  return fs::path(db.string() + ".jobs");
}

}  // namespace rheo

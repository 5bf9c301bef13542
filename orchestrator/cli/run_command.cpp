// `rheosweep run`: the command line's options turned into RunOptions for run_campaign.
#include <cstdint>

#include "commands.hpp"

namespace rheo::cli {

int cmd_run(const std::filesystem::path& file, const std::filesystem::path& db,
            RunCommandOptions options) {
  RunOptions& run = options.run;
  run.campaign_file = file;
  run.db = db;
  std::optional<std::filesystem::path> worker_path;
  if (options.worker) worker_path = *options.worker;
  run.worker_command = {find_worker(worker_path).string()};
  if (options.timeout_s) run.timeout = std::chrono::seconds(*options.timeout_s);
  run.kill_grace =
      std::chrono::milliseconds(static_cast<std::int64_t>(options.kill_grace_s * 1000.0));
  if (options.retry_delay_s) {
    run.backoff_initial =
        std::chrono::milliseconds(static_cast<std::int64_t>(*options.retry_delay_s * 1000.0));
  }
  return run_campaign(run);
}

}  // namespace rheo::cli

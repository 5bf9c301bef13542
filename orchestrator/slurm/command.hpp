#pragma once
// Runs a Slurm client command (sbatch, squeue, ...) and captures what it printed.
#include <string>
#include <vector>

namespace rheo::slurm {

struct CommandResult {
  int status = 0;   ///< exit status; 128 + signal if killed; 127 if it could not be started
  std::string out;  ///< stdout
  std::string err;  ///< stderr (or why it could not be started)
  bool ok() const { return status == 0; }
};

/// Runs ARGV (argv[0] looked up in PATH) with stdin from /dev/null and waits for it. Never
/// throws for a failing command; throws std::runtime_error only if pipes cannot be created.
CommandResult run_command(const std::vector<std::string>& argv);

/// "sbatch --parsable x.sh" for messages.
std::string join_command(const std::vector<std::string>& argv);

}  // namespace rheo::slurm

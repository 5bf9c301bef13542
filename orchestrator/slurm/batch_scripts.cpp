// The scripts a Slurm job runs: the worker wrapper (slurm-job.sh in the job directory) and
// the #SBATCH options of every batch script.
#include <sstream>

#include "rheo/util/atomic_file.hpp"
#include "slurm_impl.hpp"

namespace rheo {
namespace fs = std::filesystem;
using namespace slurm;
using Clock = SlurmExecutor::Impl::Clock;

void SlurmExecutor::Impl::write_wrapper(const Launch& launch,
                                        const std::vector<std::string>& command) {
  std::string quoted;
  for (const auto& arg : command) quoted += (quoted.empty() ? "" : " ") + shell_quote(arg);
  std::ostringstream script;
  script << "#!/bin/bash\n"
         << "# rheosweep: runs the worker of job " << launch.job_id << " under Slurm and\n"
         << "# records its start, stdout, SIGTERM and exit status in this directory.\n"
         << "cd " << shell_quote(launch.job_dir.string()) << " || exit 97\n"
         << "if [[ -n ${SLURM_ARRAY_JOB_ID:-} ]]; then "
            "id=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}; else id=${SLURM_JOB_ID:-none}; "
            "fi\n"
         << "term=0\n"
         << "worker=\n"
         << "trap 'term=1; printf \"TERM %s\\n\" \"$(date +%s)\" > " << kSignalFile
         << "; [[ -n $worker ]] && kill -TERM \"$worker\" 2>/dev/null' TERM\n"
         << quoted << " > " << kStdoutFile << " 2> " << kStderrFile << " &\n"
         << "worker=$!\n"
         << "if [[ -n ${RHEO_SLURM_WATCH_CANCEL:-} ]]; then  # packed allocation: "
            "slurm.cancel stops this worker\n"
         << "  ( while kill -0 \"$worker\" 2>/dev/null; do\n"
         << "      if [[ -s " << kCancelFile << " ]]; then sig=$(<" << kCancelFile << "); rm -f "
         << kCancelFile << "; kill -\"$sig\" \"$worker\" 2>/dev/null; fi\n"
         << "      sleep 1\n"
         << "    done ) &\n"
         << "fi\n"
         << "printf '%s %s %s %s\\n' \"$id\" \"$(hostname)\" \"$worker\" \"$(date +%s)\" > "
         << kStartedFile << ".tmp && mv -f " << kStartedFile << ".tmp " << kStartedFile << "\n"
         << "wait \"$worker\"; rc=$?\n"
         << "# A trap interrupts wait (status > 128): wait again for the worker's own status.\n"
         << "while (( term == 1 && rc > 128 )); do term=2; wait \"$worker\"; s=$?; "
            "(( s == 127 )) && break; rc=$s; done\n"
         << "printf '%s\\n' \"$rc\" > " << kExitCodeFile << ".tmp && mv -f " << kExitCodeFile
         << ".tmp " << kExitCodeFile << "\n"
         << "exit \"$rc\"\n";
  util::write_file_atomically(launch.job_dir / kWrapperFile, script.str());
}

std::string SlurmExecutor::Impl::sbatch_header(const std::string& name,
                                               const std::string& time_limit, int ranks, int cores,
                                               const fs::path& output,
                                               const fs::path& chdir) const {
  std::ostringstream header;
  header << "#!/bin/bash\n"
         << "#SBATCH --job-name=" << name << "\n"
         << "#SBATCH --time=" << time_limit << "\n"
         << "#SBATCH --ntasks=" << ranks << "\n"
         << "#SBATCH --cpus-per-task=" << std::max(1, cores / std::max(1, ranks)) << "\n"
         << "#SBATCH --signal=B:TERM@" << settings.checkpoint_signal_lead_s << "\n"
         << "#SBATCH --no-requeue\n"
         << "#SBATCH --output=" << output.string() << "\n"
         << "#SBATCH --chdir=" << chdir.string() << "\n";
  if (!settings.partition.empty()) header << "#SBATCH --partition=" << settings.partition << "\n";
  if (!settings.account.empty()) header << "#SBATCH --account=" << settings.account << "\n";
  if (!settings.qos.empty()) header << "#SBATCH --qos=" << settings.qos << "\n";
  for (const auto& option : settings.extra_sbatch) header << "#SBATCH " << option << "\n";
  return header.str();
}

}  // namespace rheo

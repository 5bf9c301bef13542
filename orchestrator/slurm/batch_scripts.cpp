// The scripts a Slurm job runs (batch_scripts.hpp), and the executor's use of them.
#include "batch_scripts.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "rheo/util/atomic_file.hpp"
#include "rheo/util/encode.hpp"
#include "slurm_impl.hpp"
#include "slurm_scripts.hpp"

namespace rheo::slurm {
namespace fs = std::filesystem;

namespace {

/// TEXT as the value of one "#SBATCH" line: a control character (a newline ends the line, and
/// sbatch reads no #SBATCH line after the first shell line) is refused, whatever validated it.
const std::string& directive(const std::string& text, const std::string& option) {
  if (auto problem = util::control_character_problem(text))
    throw std::runtime_error("#SBATCH " + option + ": " + *problem +
                             " (it would end the #SBATCH line and run the rest as a shell line)");
  return text;
}

}  // namespace

std::string render_script(std::string_view template_text,
                          const std::vector<util::Substitution>& values) {
  std::string kept;
  kept.reserve(template_text.size());
  for (std::size_t begin = 0; begin < template_text.size();) {
    const auto end = template_text.find('\n', begin);
    const auto next = end == std::string_view::npos ? template_text.size() : end + 1;
    const std::string_view line = template_text.substr(begin, next - begin);
    if (line.substr(0, 2) != "#%") kept += line;
    begin = next;
  }
  std::string out = util::substitute(kept, values);
  if (const auto open = out.find("{{"); open != std::string::npos) {
    const auto close = out.find("}}", open);
    throw std::logic_error("Slurm script template: placeholder " +
                           out.substr(open, close == std::string::npos ? 2 : close + 2 - open) +
                           " has no value");
  }
  return out;
}

std::string worker_wrapper_script(const std::string& job_id, const fs::path& job_dir,
                                  const std::vector<std::string>& command) {
  std::string quoted;
  for (const auto& arg : command) quoted += (quoted.empty() ? "" : " ") + util::shell_quote(arg);
  return render_script(embedded::kSlurmWorkerWrapper,
                       {{"{{JOB_ID}}", util::shell_comment(job_id)},
                        {"{{JOB_DIR}}", util::shell_quote(job_dir.string())},
                        {"{{COMMAND}}", quoted},
                        {"{{STARTED_FILE}}", kStartedFile},
                        {"{{STDOUT_FILE}}", kStdoutFile},
                        {"{{STDERR_FILE}}", kStderrFile},
                        {"{{SIGNAL_FILE}}", kSignalFile},
                        {"{{EXIT_CODE_FILE}}", kExitCodeFile},
                        {"{{CANCEL_FILE}}", kCancelFile}});
}

std::string sbatch_options(const SlurmSettings& settings, const BatchOptions& options) {
  std::ostringstream lines;
  lines << "#SBATCH --job-name=" << directive(options.name, "--job-name") << "\n"
        << "#SBATCH --time=" << options.time_limit << "\n"
        << "#SBATCH --ntasks=" << options.ranks << "\n"
        << "#SBATCH --cpus-per-task=" << std::max(1, options.cores / std::max(1, options.ranks))
        << "\n"
        << "#SBATCH --signal=B:TERM@" << settings.checkpoint_signal_lead_s << "\n"
        << "#SBATCH --no-requeue\n"
        << "#SBATCH --output=" << directive(options.output.string(), "--output") << "\n"
        << "#SBATCH --chdir=" << directive(options.chdir.string(), "--chdir") << "\n";
  if (!settings.partition.empty())
    lines << "#SBATCH --partition=" << directive(settings.partition, "--partition") << "\n";
  if (!settings.account.empty())
    lines << "#SBATCH --account=" << directive(settings.account, "--account") << "\n";
  if (!settings.qos.empty()) lines << "#SBATCH --qos=" << directive(settings.qos, "--qos") << "\n";
  for (const auto& option : settings.extra_sbatch)
    lines << "#SBATCH " << directive(option, "(extra_sbatch)") << "\n";
  return lines.str();
}

std::string manifest_text(const std::vector<fs::path>& job_dirs) {
  std::string text;
  for (const auto& dir : job_dirs) {
    if (auto problem = util::control_character_problem(dir.string()))
      throw std::runtime_error("job directory in a Slurm manifest: " + *problem +
                               " (the manifest has one directory per line)");
    text += dir.string() + "\n";
  }
  return text;
}

std::string single_batch_script(const std::string& sbatch_lines, const fs::path& wrapper) {
  return render_script(
      embedded::kSlurmBatchSingle,
      {{"{{SBATCH_OPTIONS}}", sbatch_lines}, {"{{WRAPPER}}", util::shell_quote(wrapper.string())}});
}

std::string array_batch_script(const std::string& sbatch_lines, std::size_t jobs,
                               const fs::path& manifest) {
  return render_script(embedded::kSlurmBatchArray,
                       {{"{{SBATCH_OPTIONS}}", sbatch_lines},
                        {"{{LAST_INDEX}}", std::to_string(jobs - 1)},
                        {"{{MANIFEST}}", util::shell_quote(manifest.string())},
                        {"{{WRAPPER_FILE}}", kWrapperFile}});
}

std::string allocation_batch_script(const std::string& sbatch_lines, std::size_t slots,
                                    const fs::path& manifest) {
  return render_script(embedded::kSlurmBatchAllocation,
                       {{"{{SBATCH_OPTIONS}}", sbatch_lines},
                        {"{{MANIFEST}}", util::shell_quote(manifest.string())},
                        {"{{SLOTS}}", std::to_string(slots)},
                        {"{{CLAIM_DIR}}", kClaimDir},
                        {"{{WRAPPER_FILE}}", kWrapperFile}});
}

}  // namespace rheo::slurm

namespace rheo {

void SlurmExecutor::Impl::write_wrapper(const Launch& launch,
                                        const std::vector<std::string>& command) {
  util::write_file_atomically(launch.job_dir / slurm::kWrapperFile,
                              slurm::worker_wrapper_script(launch.job_id, launch.job_dir, command));
}

std::string SlurmExecutor::Impl::sbatch_header(const std::string& name,
                                               const std::string& time_limit, int ranks, int cores,
                                               const std::filesystem::path& output,
                                               const std::filesystem::path& chdir) const {
  return slurm::sbatch_options(settings, {name, time_limit, ranks, cores, output, chdir});
}

}  // namespace rheo

// The Slurm batch scripts rendered from orchestrator/slurm/scripts/*.sh: byte for byte what
// the executor wrote before the templates existed (pinned below), valid bash, and a template
// whose placeholder has no value is refused. No Slurm needed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "batch_scripts.hpp"

using namespace rheo;
using namespace rheo::slurm;

namespace {

const std::string kWrapper = R"sh(#!/bin/bash
# rheosweep: runs the worker of job 0123456789abcdef under Slurm and
# records its start, stdout, SIGTERM and exit status in this directory.
cd '/sweep/db.jobs/it'\''s here' || exit 97
if [[ -n ${SLURM_ARRAY_JOB_ID:-} ]]; then id=${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}; else id=${SLURM_JOB_ID:-none}; fi
term=0
worker=
trap 'term=1; printf "TERM %s\n" "$(date +%s)" > slurm.signal; [[ -n $worker ]] && kill -TERM "$worker" 2>/dev/null' TERM
'/usr/bin/rheosweep-worker' '--job' '/sweep/db.jobs/x y/JOB.json' > slurm.stdout 2> slurm.stderr &
worker=$!
if [[ -n ${RHEO_SLURM_WATCH_CANCEL:-} ]]; then  # packed allocation: slurm.cancel stops this worker
  ( while kill -0 "$worker" 2>/dev/null; do
      if [[ -s slurm.cancel ]]; then sig=$(<slurm.cancel); rm -f slurm.cancel; kill -"$sig" "$worker" 2>/dev/null; fi
      sleep 1
    done ) &
fi
printf '%s %s %s %s\n' "$id" "$(hostname)" "$worker" "$(date +%s)" > slurm.started.tmp && mv -f slurm.started.tmp slurm.started
wait "$worker"; rc=$?
# A trap interrupts wait (status > 128): wait again for the worker's own status.
while (( term == 1 && rc > 128 )); do term=2; wait "$worker"; s=$?; (( s == 127 )) && break; rc=$s; done
printf '%s\n' "$rc" > slurm.exit_code.tmp && mv -f slurm.exit_code.tmp slurm.exit_code
exit "$rc"
)sh";

const std::string kSingle = R"sh(#!/bin/bash
#SBATCH --job-name=x
exec /bin/bash '/sweep/db.jobs/it'\''s here/slurm-job.sh'
)sh";

const std::string kArray = R"sh(#!/bin/bash
#SBATCH --job-name=x
#SBATCH --array=0-2
job_dir=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" '/sweep/db.jobs/slurm/array-7.dirs')
exec /bin/bash "$job_dir/slurm-job.sh"
)sh";

const std::string kAllocation = R"sh(#!/bin/bash
#SBATCH --job-name=x
mapfile -t dirs < '/sweep/db.jobs/slurm/alloc-7.dirs'
slots=4
run_lane() {
  local lane=$1 i stop=0 wrapper=
  trap 'stop=1; [[ -n $wrapper ]] && kill -TERM "$wrapper" 2>/dev/null' TERM
  for ((i = lane; i < ${#dirs[@]}; i += slots)); do
    ((stop)) && break
    mkdir "${dirs[i]}/slurm.claim" 2>/dev/null || continue
    RHEO_SLURM_WATCH_CANCEL=1 /bin/bash "${dirs[i]}/slurm-job.sh" &
    wrapper=$!
    wait "$wrapper"; while kill -0 "$wrapper" 2>/dev/null; do wait "$wrapper"; done
    wrapper=
  done
}
lanes=()
trap 'for p in "${lanes[@]}"; do kill -TERM "$p" 2>/dev/null; done' TERM
for ((lane = 0; lane < slots; ++lane)); do run_lane "$lane" & lanes+=($!); done
wait; while [[ -n $(jobs -rp) ]]; do wait; done
exit 0
)sh";

const std::string kSbatchLines = "#SBATCH --job-name=x\n";

/// bash -n (syntax only) on TEXT.
bool bash_accepts(const std::string& text) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("rheo-batch-script-" + std::to_string(::getpid()) + ".sh");
  std::ofstream(file) << text;
  const int status = std::system(("bash -n '" + file.string() + "'").c_str());
  std::filesystem::remove(file);
  return status == 0;
}

std::string wrapper() {
  return worker_wrapper_script(
      "0123456789abcdef", "/sweep/db.jobs/it's here",
      {"/usr/bin/rheosweep-worker", "--job", "/sweep/db.jobs/x y/JOB.json"});
}

}  // namespace

TEST(BatchScripts, WorkerWrapperIsTheScriptOfBefore) {
  EXPECT_EQ(wrapper(), kWrapper);
  EXPECT_TRUE(bash_accepts(wrapper()));
}

TEST(BatchScripts, SingleArrayAndAllocationAreTheScriptsOfBefore) {
  const std::string single =
      single_batch_script(kSbatchLines, "/sweep/db.jobs/it's here/slurm-job.sh");
  const std::string array =
      array_batch_script(kSbatchLines, 3, "/sweep/db.jobs/slurm/array-7.dirs");
  const std::string allocation =
      allocation_batch_script(kSbatchLines, 4, "/sweep/db.jobs/slurm/alloc-7.dirs");
  EXPECT_EQ(single, kSingle);
  EXPECT_EQ(array, kArray);
  EXPECT_EQ(allocation, kAllocation);
  for (const auto* script : {&single, &array, &allocation}) EXPECT_TRUE(bash_accepts(*script));
}

TEST(BatchScripts, SbatchOptionsCarryTheSettings) {
  SlurmSettings settings;
  settings.partition = "short";
  settings.qos = "normal";
  settings.extra_sbatch = {"--exclusive"};
  const std::string lines = sbatch_options(settings, {"rheo-ab.1", "00:05:00", 2, 8, "/o", "/d"});
  EXPECT_NE(lines.find("#SBATCH --job-name=rheo-ab.1\n"), std::string::npos);
  EXPECT_NE(lines.find("#SBATCH --ntasks=2\n#SBATCH --cpus-per-task=4\n"), std::string::npos);
  EXPECT_NE(lines.find("#SBATCH --partition=short\n"), std::string::npos);
  EXPECT_NE(lines.find("#SBATCH --qos=normal\n"), std::string::npos);
  EXPECT_EQ(lines.find("--account"), std::string::npos);
  EXPECT_NE(lines.find("#SBATCH --exclusive\n"), std::string::npos);
}

TEST(BatchScripts, TemplateCommentsGoAndAPlaceholderWithoutValueIsRefused) {
  EXPECT_EQ(render_script("#!/bin/bash\n#% about this template\necho {{A}}\n", {{"{{A}}", "1"}}),
            "#!/bin/bash\necho 1\n");
  try {
    render_script("echo {{A}} {{B}}\n", {{"{{A}}", "1"}});
    FAIL() << "expected std::logic_error";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("{{B}}"), std::string::npos) << e.what();
  }
}

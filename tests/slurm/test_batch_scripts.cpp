// The Slurm batch scripts rendered from orchestrator/slurm/scripts/*.sh: byte for byte what
// the executor wrote before the templates existed (pinned below), valid bash, and a template
// whose placeholder has no value is refused. No Slurm needed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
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

// --- issue 17: no shell line from a campaign or a path -----------------------------------

namespace {

std::string refusal(const std::function<void()>& write) {
  try {
    write();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(BatchScripts, AnSbatchValueWithAControlCharacterIsRefusedNotWritten) {
  const BatchOptions plain{"rheo-ab.1", "00:05:00", 1, 1, "/o", "/d"};
  struct Case {
    std::function<void(SlurmSettings&, BatchOptions&)> set;
    std::string option;
  };
  const std::vector<Case> cases{
      {[](SlurmSettings& s, BatchOptions&) { s.partition = "short\necho pwned"; }, "--partition"},
      {[](SlurmSettings& s, BatchOptions&) { s.account = "acct\r"; }, "--account"},
      {[](SlurmSettings& s, BatchOptions&) { s.qos = "q\x1b[2J"; }, "--qos"},
      {[](SlurmSettings& s, BatchOptions&) {
         s.extra_sbatch = {"--exclusive", "--x\ntouch y"};
       },
       "(extra_sbatch)"},
      {[](SlurmSettings&, BatchOptions& o) { o.output = "/sweep/a\nb/slurm-%j.log"; }, "--output"},
      {[](SlurmSettings&, BatchOptions& o) { o.chdir = "/sweep/a\nb"; }, "--chdir"},
      {[](SlurmSettings&, BatchOptions& o) { o.name = "rheo-\tx"; }, "--job-name"},
  };
  for (const auto& c : cases) {
    SlurmSettings settings;
    BatchOptions options = plain;
    c.set(settings, options);
    const std::string message = refusal([&] { sbatch_options(settings, options); });
    EXPECT_EQ(message.rfind("#SBATCH " + c.option + ": contains ", 0), 0u) << message;
    EXPECT_NE(message.find("expected text without control characters"), std::string::npos)
        << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  // Quotes, spaces, backslashes and '#' are no line break: written as given.
  SlurmSettings settings;
  settings.partition = "a'b\\c #d";
  EXPECT_NE(sbatch_options(settings, plain).find("#SBATCH --partition=a'b\\c #d\n"),
            std::string::npos);
}

TEST(BatchScripts, AManifestLineIsOneJobDirectory) {
  EXPECT_EQ(manifest_text({"/s/a", "/s/it's b"}), "/s/a\n/s/it's b\n");
  const std::string message = refusal([] { manifest_text({"/s/a", "/s/b\n/etc"}); });
  EXPECT_NE(message.find("contains a newline"), std::string::npos) << message;
}

TEST(BatchScripts, TheWrapperQuotesEveryWordAndItsCommentHoldsNoLineBreak) {
  const std::string script =
      worker_wrapper_script("id\ntouch /tmp/pwned-by-job-id", "/s/dir with 'quote'\n$(x)",
                            {"/usr/bin/w", "--job", "a\nb\\c`d`"});
  EXPECT_TRUE(bash_accepts(script));
  EXPECT_EQ(script.find("\ntouch /tmp/pwned-by-job-id"), std::string::npos) << script;
  EXPECT_NE(script.find("cd '/s/dir with '\\''quote'\\''\n$(x)' || exit 97"), std::string::npos)
      << script;
  EXPECT_NE(script.find("'/usr/bin/w' '--job' 'a\nb\\c`d`' >"), std::string::npos) << script;
}

TEST(BatchScripts, SlurmSettingsWithControlCharactersFailValidationAtTheirPointer) {
  const auto error_of = [](const nlohmann::json& backend) -> std::string {
    try {
      backend_settings_from_json(backend);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  for (const char* key : {"partition", "account", "qos", "submissions_dir"}) {
    const std::string message =
        error_of({{"slurm", {{key, std::string("short\n#SBATCH --array=0-9")}}}});
    EXPECT_EQ(message.rfind("/backend/slurm/" + std::string(key) +
                                ": contains a newline (\\n) at byte 5; expected text without "
                                "control characters, found \"short\\n#SBATCH --array=0-9\"",
                            0),
              0u)
        << message;
  }
  EXPECT_NE(error_of({{"slurm", {{"extra_sbatch", {"--exclusive", "--x\ry"}}}}})
                .find("/backend/slurm/extra_sbatch/1: contains a carriage return (\\r) at byte 3"),
            std::string::npos);
  EXPECT_NE(error_of({{"slurm", {{"mpi_launcher", {"srun", "-n\t4"}}}}})
                .find("/backend/slurm/mpi_launcher/1: contains a tab"),
            std::string::npos);
  EXPECT_EQ(error_of({{"slurm", {{"partition", "a'b #c"}}}}), "");
}

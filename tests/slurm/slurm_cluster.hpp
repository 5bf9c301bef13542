#pragma once
// The real Slurm the Slurm tests need: started for this test process when none answers (as root,
// with scripts/slurm-up.sh) and stopped at exit if this process started it. Without root and
// without a running Slurm the tests skip, unless CI=true or RHEO_REQUIRE_SLURM=1: then they fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace rheo::slurm_test {

inline bool slurm_required() {
  const char* ci = std::getenv("CI");
  const char* require = std::getenv("RHEO_REQUIRE_SLURM");
  return (ci != nullptr && std::string(ci) == "true") ||
         (require != nullptr && std::string(require) == "1");
}

inline bool slurm_answers() {
  return std::system(
             "sinfo -h -o %T 2>/dev/null | grep -Eq '^(idle|mixed|allocated|completing)'") == 0;
}

/// Starts Slurm for this test process when none answers (as root, with scripts/slurm-up.sh)
/// and stops at exit what it started (scripts/slurm-down.sh, with the same private state dir).
/// Under ctest the slurm_up fixture has usually started it already, and nothing happens here.
class SlurmCluster {
 public:
  static SlurmCluster& instance() {
    static SlurmCluster cluster;
    return cluster;
  }
  /// Empty when Slurm is usable, else why not.
  const std::string& unavailable() const { return unavailable_; }
  ~SlurmCluster() {
    if (started_) std::system(script("slurm-down.sh").c_str());
  }

 private:
  SlurmCluster() {
    if (slurm_answers()) return;
    if (::geteuid() != 0) {
      unavailable_ =
          "no Slurm answers (sinfo) and not root, so scripts/slurm-up.sh cannot start one";
      return;
    }
    state_dir_ =
        std::filesystem::temp_directory_path() / ("rheo-slurm-state-" + std::to_string(::getpid()));
    const int status = std::system(script("slurm-up.sh").c_str());
    started_ = std::filesystem::exists(state_dir_);
    if (status != 0 || !slurm_answers())
      unavailable_ = "scripts/slurm-up.sh failed (status " + std::to_string(status) +
                     "); see /var/log/slurm/*.log";
  }
  std::string script(const std::string& name) const {
    return "RHEO_SLURM_STATE_DIR='" + state_dir_.string() + "' '" + RHEO_SOURCE_DIR + "/scripts/" +
           name + "' >&2";
  }
  std::string unavailable_;
  std::filesystem::path state_dir_;
  bool started_ = false;
};

}  // namespace rheo::slurm_test

#define REQUIRE_SLURM()                                                                  \
  do {                                                                                   \
    const std::string& why = ::rheo::slurm_test::SlurmCluster::instance().unavailable(); \
    if (!why.empty()) {                                                                  \
      if (::rheo::slurm_test::slurm_required())                                          \
        FAIL() << "Slurm is required here (CI/RHEO_REQUIRE_SLURM): " << why;             \
      GTEST_SKIP() << "no Slurm: " << why << " (run as root, or start Slurm first)";     \
    }                                                                                    \
  } while (false)

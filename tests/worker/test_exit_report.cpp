// How the worker's process ends outside run_worker's return (worker/src/exit_report.hpp):
// without LAMMPS, from a LAMMPS log written here and signals raised here. What ends the process
// runs in a death-test child, its stdout redirected into a file.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "exit_report.hpp"
#include "rheo/protocol.hpp"

namespace rheo::worker {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("rheo_exit_report_test_" + std::to_string(::getpid()) + name);
}

std::string read_file(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The one event line report_exit_inside_lammps writes now, decoded; nullopt when it writes
/// nothing.
std::optional<ParsedEvent> reported_event() {
  ::testing::internal::CaptureStdout();
  report_exit_inside_lammps();
  std::string out = ::testing::internal::GetCapturedStdout();
  if (out.empty()) return std::nullopt;
  EXPECT_TRUE(out.ends_with("\n")) << out;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "more than one line: " << out;
  out.pop_back();
  const DecodedLine decoded = decode_event_line(out);
  EXPECT_TRUE(decoded.event.has_value()) << decoded.error << ": " << out;
  return decoded.event;
}

class ExitReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ofstream(log_) << "LAMMPS (29 Sep 2021)\nrun 100\nERROR: Lost atoms: original 300 "
                           "current 299 (src/thermo.cpp:487)\nLast command: run 100 pre no post "
                           "no\n";
  }
  void TearDown() override {
    disarm_exit_report();
    fs::remove(log_);
  }
  const fs::path log_ = temp_file("log.lammps");
  static constexpr const char* kLammpsError =
      "ERROR: Lost atoms: original 300 current 299 (src/thermo.cpp:487) | Last command: run 100 "
      "pre no post no";
};

TEST(LammpsLog, ErrorLineAndLastCommandAreExtracted) {
  const auto file = temp_file("log.lammps");
  {
    std::ofstream out(file);
    out << "LAMMPS (29 Sep 2021)\nERROR: first\nLast command: a\nrun 100\nERROR: Lost atoms: "
           "original 300 current 299 (src/thermo.cpp:487)\nLast command: run 100 pre no post "
           "no\n";
  }
  EXPECT_EQ(lammps_error_from_log(file),
            "ERROR: Lost atoms: original 300 current 299 (src/thermo.cpp:487) | Last command: run "
            "100 pre no post no");
  std::ofstream(file, std::ios::trunc) << "ERROR: without a command\n";
  EXPECT_EQ(lammps_error_from_log(file), "ERROR: without a command");
  std::ofstream(file, std::ios::trunc) << "all fine\n";
  EXPECT_EQ(lammps_error_from_log(file), "");
  EXPECT_EQ(lammps_error_from_log(temp_file("missing")), "");
  fs::remove(file);
}

TEST_F(ExitReportTest, NothingIsReportedUnlessArmed) {
  EXPECT_FALSE(reported_event().has_value());
  arm_exit_report(log_, true);
  disarm_exit_report();
  EXPECT_FALSE(reported_event().has_value());
}

TEST_F(ExitReportTest, AnExitInsideLammpsIsOneErrorEventWithLammpsMessage) {
  arm_exit_report(log_, true);
  const auto event = reported_event();
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->type, EventType::error);
  EXPECT_EQ(event->body.at("kind"), "lammps");
  EXPECT_EQ(event->body.at("message"), kLammpsError);
  EXPECT_FALSE(reported_event().has_value()) << "reported twice";
}

TEST_F(ExitReportTest, ALogWithoutAnErrorLineIsNamed) {
  std::ofstream(log_, std::ios::trunc) << "all fine\n";
  arm_exit_report(log_, true);
  const auto event = reported_event();
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->body.at("message"),
            "LAMMPS ended the process without an ERROR line in " + log_.string());
}

TEST_F(ExitReportTest, RanksThatDoNotSpeakTheProtocolReportNothing) {
  arm_exit_report(log_, false);
  EXPECT_FALSE(reported_event().has_value());
}

TEST_F(ExitReportTest, AnErrorReadingARestartFileIsAnUnusableCheckpoint) {
  arm_exit_report(log_, true);
  const fs::path restart = "/jobs/j1/checkpoint-100.restart";
  {
    RestartReadGuard guard(restart, true);
    const auto event = reported_event();
    ASSERT_TRUE(event.has_value());
    EXPECT_EQ(event->body.at("kind"), "checkpoint");
    EXPECT_EQ(event->body.at("message"),
              restart.string() +
                  ": unusable checkpoint: LAMMPS cannot read the restart file: " + kLammpsError);
  }
  arm_exit_report(log_, true);
  const auto after = reported_event();  // the guard is gone: LAMMPS's own error again
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->body.at("kind"), "lammps");
}

/// In a death-test child: stdout into FILE.
void stdout_into(const fs::path& file) {
  std::fflush(stdout);
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0 || ::dup2(fd, STDOUT_FILENO) < 0) std::_Exit(99);
  ::close(fd);
}

TEST(RestartReadGuardDeath, ACrashReadingTheRestartFileExits1WithTheCheckpointError) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  // The death-test child runs this test again as a new process: it inherits the parent's path.
  const char* inherited = std::getenv("RHEO_EXIT_REPORT_TEST_OUT");
  const fs::path out = inherited != nullptr ? fs::path(inherited) : temp_file("crash.out");
  ::setenv("RHEO_EXIT_REPORT_TEST_OUT", out.c_str(), 1);
  const fs::path restart = "/jobs/j1/checkpoint-7.restart";
  EXPECT_EXIT(
      {
        stdout_into(out);
        const RestartReadGuard guard(restart, true);
        std::raise(SIGSEGV);
      },
      ::testing::ExitedWithCode(kExitFailed), "");
  std::string line = read_file(out);
  ASSERT_TRUE(line.ends_with("\n")) << line;
  line.pop_back();
  const DecodedLine decoded = decode_event_line(line);
  ASSERT_TRUE(decoded.event.has_value()) << decoded.error << ": " << line;
  EXPECT_EQ(decoded.event->body.at("kind"), "checkpoint");
  EXPECT_EQ(decoded.event->body.at("message"),
            restart.string() + ": unusable checkpoint: LAMMPS crashed reading the restart file");
  fs::remove(out);
  ::unsetenv("RHEO_EXIT_REPORT_TEST_OUT");
}

TEST(RestartReadGuardDeath, AStopSignalReadingTheRestartFileEndsTheProcessAtOnce) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        install_exit_handlers();
        const RestartReadGuard guard("/jobs/j1/checkpoint-7.restart", true);
        std::raise(SIGTERM);
        std::_Exit(0);  // not reached: SIGTERM kills
      },
      ::testing::KilledBySignal(SIGTERM), "");
}

TEST(StopSignalDeath, SigtermAndSigintBecomeAStopRequestOnceTheHandlersAreInstalled) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  for (const int signal : {SIGTERM, SIGINT}) {
    EXPECT_EXIT(
        {
          install_exit_handlers();
          if (stop_requested()) std::_Exit(2);
          std::raise(signal);
          std::_Exit(stop_requested() ? 0 : 3);
        },
        ::testing::ExitedWithCode(0), "")
        << "signal " << signal;
  }
}

TEST(StopSignalDeath, AfterTheGuardTheStopSignalIsARequestAgain) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        install_exit_handlers();
        { const RestartReadGuard guard("/jobs/j1/checkpoint-7.restart", false); }
        std::raise(SIGTERM);
        std::_Exit(stop_requested() ? 0 : 3);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace rheo::worker

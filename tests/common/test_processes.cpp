// rheo/util/processes.hpp against processes this test starts and ends itself.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <string>

#include "rheo/util/processes.hpp"

namespace rheo::util {
namespace {

TEST(Processes, SeesThisProcessItsArgumentsParentAndOwner) {
  const pid_t self = ::getpid();
  const auto all = list_processes();
  EXPECT_NE(std::find(all.begin(), all.end(), self), all.end());
  EXPECT_TRUE(process_running(self));
  EXPECT_EQ(parent_process(self), ::getppid());
  EXPECT_EQ(process_owner(self), ::getuid());
  EXPECT_TRUE(runs_this_executable(self));
  const auto argv = process_argv(self);
  ASSERT_FALSE(argv.empty());
  EXPECT_NE(argv[0].find("common_tests"), std::string::npos) << argv[0];
}

TEST(Processes, AChildIsSeenWithItsArgvThenAsAZombieThenNotAtAll) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::execl("/bin/sleep", "sleep", "30", "0.5", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Until exec is done the child's argv is this program's.
  std::vector<std::string> argv;
  for (int i = 0; i < 500 && (argv.size() != 3 || argv[0] != "sleep"); ++i) {
    ::usleep(10000);
    argv = process_argv(child);
  }
  ASSERT_EQ(argv.size(), 3U);
  EXPECT_EQ(argv[1], "30");
  EXPECT_EQ(argv[2], "0.5");
  EXPECT_TRUE(process_running(child));
  EXPECT_EQ(parent_process(child), ::getpid());
  EXPECT_FALSE(runs_this_executable(child));

  ::kill(child, SIGKILL);
  siginfo_t info{};
  ASSERT_EQ(::waitid(P_PID, static_cast<id_t>(child), &info, WEXITED | WNOWAIT), 0);
  EXPECT_FALSE(process_running(child));  // a zombie until reaped
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_FALSE(process_running(child));
  EXPECT_TRUE(process_argv(child).empty());
  EXPECT_EQ(parent_process(child), 0);
  EXPECT_FALSE(process_owner(child).has_value());
}

}  // namespace
}  // namespace rheo::util

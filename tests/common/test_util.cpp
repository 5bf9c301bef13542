// The shared primitives of rheo/util: atomic file write, PATH lookup, placeholder substitution.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <system_error>

#include "rheo/util/atomic_file.hpp"
#include "rheo/util/search_path.hpp"
#include "rheo/util/substitute.hpp"
#include "support/file_text.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace rheo::util;

using rheo::test::read_file;
using rheo::test::TempDir;

namespace {

void make_executable(const fs::path& p) {
  std::ofstream(p) << "#!/bin/sh\n";
  ::chmod(p.c_str(), 0755);
}

}  // namespace

TEST(AtomicFile, WritesAndReplacesTheWholeContentWithoutLeavingTheTemporary) {
  TempDir dir;
  const fs::path file = dir.path() / "JOB.json";
  write_file_atomically(file, "first\n");
  EXPECT_EQ(read_file(file), "first\n");
  const std::string big(1 << 20, 'x');
  write_file_atomically(file, big);
  EXPECT_EQ(read_file(file), big);
  write_file_atomically(file, "");
  EXPECT_EQ(read_file(file), "");
  EXPECT_FALSE(fs::exists(dir.path() / "JOB.json.tmp"));
}

TEST(AtomicFile, ADerivedFileIsWrittenOnlyWhenItsContentChanges) {
  TempDir dir;
  const fs::path file = dir.path() / "JOB.json";
  EXPECT_TRUE(update_derived_file(file, "{\"N\": 300}\n"));
  EXPECT_EQ(read_file(file), "{\"N\": 300}\n");
  const auto written = fs::last_write_time(file);
  fs::last_write_time(file, written - std::chrono::hours(1));  // a write would move it
  EXPECT_FALSE(update_derived_file(file, "{\"N\": 300}\n"));
  EXPECT_EQ(fs::last_write_time(file), written - std::chrono::hours(1));
  EXPECT_TRUE(update_derived_file(file, "{\"N\": 1000}\n"));  // same size, other content
  EXPECT_EQ(read_file(file), "{\"N\": 1000}\n");
  std::ofstream(file, std::ios::trunc).flush();  // an empty file left by a power loss
  EXPECT_TRUE(update_derived_file(file, "{\"N\": 1000}\n"));
  EXPECT_EQ(read_file(file), "{\"N\": 1000}\n");
  EXPECT_FALSE(fs::exists(dir.path() / "JOB.json.tmp"));
}

TEST(AtomicFile, AFailureNamesThePathAndLeavesTheFileAsItWas) {
  TempDir dir;
  const fs::path missing = dir.path() / "no-such-dir" / "file";
  try {
    write_file_atomically(missing, "x");
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code(), std::errc::no_such_file_or_directory);
    EXPECT_NE(std::string(e.what()).find("no-such-dir/file.tmp: cannot open for writing"),
              std::string::npos)
        << e.what();
  }
  // Renaming onto a directory fails after the temporary is written: the target is untouched.
  const fs::path target = dir.path() / "target";
  fs::create_directories(target / "inside");
  EXPECT_THROW(write_file_atomically(target, "x"), std::system_error);
  EXPECT_TRUE(fs::is_directory(target / "inside"));
}

TEST(SearchPath, FindsTheFirstExecutableInOrderAndSkipsWhatIsNot) {
  TempDir dir;
  const fs::path a = dir.path() / "a", b = dir.path() / "b";
  fs::create_directories(a);
  fs::create_directories(b);
  std::ofstream(a / "tool") << "not executable\n";
  make_executable(b / "tool");
  fs::create_directories(a / "dir-tool");  // a directory is not an executable file
  make_executable(b / "dir-tool");
  const std::string path = ":" + a.string() + "::" + b.string();
  EXPECT_EQ(find_executable("tool", path), b / "tool");
  EXPECT_EQ(find_executable("dir-tool", path), b / "dir-tool");
  EXPECT_EQ(find_executable("missing", path), std::nullopt);
  EXPECT_EQ(find_executable("tool", ""), std::nullopt);
  EXPECT_EQ(find_executable("", path), std::nullopt);
  // A name with a slash is taken as it is.
  EXPECT_EQ(find_executable("./x/tool", path), fs::path("./x/tool"));
  EXPECT_TRUE(is_executable_file(b / "tool"));
  EXPECT_FALSE(is_executable_file(a / "tool"));
  EXPECT_FALSE(is_executable_file(a));
}

TEST(SearchPath, FindOnPathReadsThePathVariable) {
  EXPECT_TRUE(find_on_path("sh").has_value());
  EXPECT_EQ(find_on_path("rheo-no-such-tool-anywhere"), std::nullopt);
}

TEST(Substitute, ReplacesEveryOccurrenceOfEveryPlaceholder) {
  EXPECT_EQ(substitute("-np {ranks}", {{"{ranks}", "4"}}), "-np 4");
  EXPECT_EQ(substitute("{ranks}x{ranks}", {{"{ranks}", "4"}}), "4x4");
  EXPECT_EQ(substitute("--ntasks={ranks} --cpus-per-task={cores_per_rank}",
                       {{"{ranks}", "2"}, {"{cores_per_rank}", "3"}}),
            "--ntasks=2 --cpus-per-task=3");
  EXPECT_EQ(substitute("plain", {{"{ranks}", "4"}}), "plain");
  EXPECT_EQ(substitute("{rank}{ranks", {{"{ranks}", "4"}}), "{rank}{ranks");
  EXPECT_EQ(substitute("", {{"{ranks}", "4"}}), "");
}

TEST(Substitute, ReplacedTextIsNotScannedAgain) {
  EXPECT_EQ(substitute("{a}{b}", {{"{a}", "{b}"}, {"{b}", "B"}}), "{b}B");
  EXPECT_EQ(substitute("{a}", {{"", "never"}, {"{a}", "A"}}), "A");  // an empty key matches nothing
}

TEST(Substitute, AppliesToEachArgument) {
  EXPECT_EQ(
      substitute_all({"mpirun", "-np", "{ranks}", "--tag={ranks}-{ranks}"}, {{"{ranks}", "8"}}),
      (std::vector<std::string>{"mpirun", "-np", "8", "--tag=8-8"}));
}

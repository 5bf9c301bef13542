// Tests of the shared test helpers (tests/support/): the temporary directory and the file
// helpers.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "support/file_text.hpp"
#include "support/temp_dir.hpp"

namespace rheo::test {
namespace {

namespace fs = std::filesystem;

TEST(TempDir, IsAFreshDirectoryRemovedWithItsContent) {
  fs::path kept;
  {
    TempDir a("rheo-support");
    TempDir b("rheo-support");
    kept = a.path();
    EXPECT_TRUE(fs::is_directory(a.path()));
    EXPECT_NE(a.path(), b.path());
    EXPECT_EQ(a.path().filename().string().rfind("rheo-support-", 0), 0U) << a.path();
    EXPECT_TRUE(fs::is_empty(a.path()));
    fs::create_directories(a.path() / "sub" / "deeper");
    write_file(a.path() / "sub" / "deeper" / "file", "x");
  }
  EXPECT_FALSE(fs::exists(kept));
}

TEST(TempDir, APrefixNoDirectoryCanHoldIsAnError) {
  EXPECT_THROW(TempDir("no-such-folder/x"), std::runtime_error);
}

TEST(FileText, WritesAndReadsBytesExactly) {
  TempDir dir;
  const std::string bytes("line\r\n\0binary\xff", 14);
  write_file(dir.path() / "f", bytes);
  EXPECT_EQ(read_file(dir.path() / "f"), bytes);
  write_file(dir.path() / "f", "short");
  EXPECT_EQ(read_file(dir.path() / "f"), "short");  // replaced, not appended
  EXPECT_EQ(read_file(dir.path() / "missing"), "");
  EXPECT_THROW(write_file(dir.path() / "missing" / "f", "x"), std::runtime_error);
}

}  // namespace
}  // namespace rheo::test

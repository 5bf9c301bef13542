// The report's output folder (report_folder.hpp): what it refuses, what it writes first.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "report_folder.hpp"
#include "rheo/output_file.hpp"

namespace rheo::analysis_detail {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class ReportFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rheo_report_folder_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = dir_ / "sweep.db";
    std::ofstream(db_) << "not really a database";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, db_;
};

TEST(ReportFolderNames, PlainFileNamesOnly) {
  for (const char* ok : {"job-1", "a.b_c", "X9"}) EXPECT_TRUE(is_plain_file_name(ok)) << ok;
  for (const char* bad : {"", ".hidden", "../x", "a/b", "a b", "a\nb", "é"})
    EXPECT_FALSE(is_plain_file_name(bad)) << bad;
  EXPECT_TRUE(is_plain_file_name(std::string(128, 'a')));
  EXPECT_FALSE(is_plain_file_name(std::string(129, 'a')));
}

TEST_F(ReportFolder, ANewFolderGetsTheMarkerAndAnIncompletePage) {
  const fs::path out = dir_ / "report";
  prepare_report_folder(out, db_);
  EXPECT_TRUE(fs::exists(out / kReportMarker));
  EXPECT_NE(read(out / "index.html").find("id=\"incomplete\""), std::string::npos);
  prepare_report_folder(out, db_);  // its own folder again: fine
}

TEST_F(ReportFolder, AFolderWithSomeoneElsesFilesIsRefused) {
  const fs::path out = dir_ / "mine";
  fs::create_directories(out);
  std::ofstream(out / "points.csv") << "precious\n";
  EXPECT_THROW(prepare_report_folder(out, db_), OutputRefused);
  EXPECT_EQ(read(out / "points.csv"), "precious\n");
  EXPECT_FALSE(fs::exists(out / kReportMarker));
}

TEST_F(ReportFolder, AFileInsteadOfAFolderIsRefused) {
  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(prepare_report_folder(dir_ / "file", db_), OutputRefused);
}

TEST_F(ReportFolder, ADatabaseNamedLikeAReportFileInTheFolderIsRefused) {
  const fs::path out = dir_ / "report";
  prepare_report_folder(out, db_);
  const fs::path db = out / "points.csv";
  std::ofstream(db) << "a database";
  EXPECT_THROW(prepare_report_folder(out, db), OutputRefused);
  EXPECT_EQ(read(db), "a database");
}

TEST_F(ReportFolder, AFileIsWrittenInPlaceOfASymlinkNotThroughIt) {
  const fs::path out = dir_ / "report";
  prepare_report_folder(out, db_);
  std::ofstream(dir_ / "precious") << "keep";
  fs::create_symlink(dir_ / "precious", out / "jobs.csv");
  write_report_file(out / "jobs.csv", "job_id\n", db_);
  EXPECT_FALSE(fs::is_symlink(out / "jobs.csv"));
  EXPECT_EQ(read(dir_ / "precious"), "keep");
  EXPECT_THROW(write_report_file(db_, "x", db_), OutputRefused);
}

}  // namespace
}  // namespace rheo::analysis_detail

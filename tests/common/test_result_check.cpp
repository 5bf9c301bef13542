// The result check (rheo/result_check.hpp): a decoded result judged against its job, every
// refusal naming the JSON pointer, what was expected and what was found.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "rheo/result_check.hpp"

using namespace rheo;
namespace fs = std::filesystem;

namespace {

/// A job directory under the system's temporary folder, removed at the end.
class JobDir {
 public:
  JobDir() {
    static std::atomic<int> count{0};
    path_ = fs::temp_directory_path() /
            ("rheo-result-check-" + std::to_string(::getpid()) + "-" + std::to_string(count++));
    fs::create_directories(path_);
  }
  ~JobDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  JobDir(const JobDir&) = delete;
  JobDir& operator=(const JobDir&) = delete;
  const fs::path& path() const { return path_; }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name, std::ios::binary) << text;
  }

 private:
  fs::path path_;
};

/// A result of job "j1" after 200 steps sampled every 100 (series: steps 0, 100, 200).
ResultEvent good_result() {
  ResultEvent r;
  r.job_id = "j1";
  r.status = Classification::done;
  r.converged = true;
  r.steps = 200;
  r.time = 4.0;
  r.strain = 0.5;
  r.wall_s = 1.5;
  r.transient_steps = 100;
  r.steady_samples = 1;
  r.stats["mu"] = ResultStat{0.1, 0.01, 0.001, 2.0, 1.0, 2, true};
  return r;
}

constexpr const char* kGoodSeries = "step,mu\n0,0.1\n100,0.1\n200,0.1\n";

std::string problem_of(const ResultEvent& r, const JobDir& dir) {
  const auto p = result_problem(r, ResultExpectation{"j1", dir.path(), 100});
  return p ? *p : "(accepted)";
}

}  // namespace

TEST(ResultCheck, AGoodResultWithItsSeriesIsAccepted) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  EXPECT_EQ(problem_of(good_result(), dir), "(accepted)");
}

TEST(ResultCheck, TheJobIdMustBeTheJobs) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  ResultEvent r = good_result();
  r.job_id = "";
  EXPECT_EQ(problem_of(r, dir), "/job_id: missing, expected \"j1\"");
  r.job_id = "j2";
  EXPECT_EQ(problem_of(r, dir), "/job_id: expected \"j1\", found \"j2\"");
}

TEST(ResultCheck, CountsMustNotBeNegative) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  ResultEvent r = good_result();
  r.steps = -5;
  EXPECT_EQ(problem_of(r, dir), "/steps: expected a non-negative integer, found -5");
  r = good_result();
  r.steady_samples = -1;
  EXPECT_EQ(problem_of(r, dir), "/steady_samples: expected a non-negative integer, found -1");
  r = good_result();
  r.transient_steps = 300;
  EXPECT_EQ(problem_of(r, dir), "/transient_steps: expected at most steps (200), found 300");
  r = good_result();
  r.stats["mu"].n = -2;
  EXPECT_EQ(problem_of(r, dir), "/stats/mu/n: expected a non-negative integer, found -2");
}

TEST(ResultCheck, RunQuantitiesMustBeFiniteAndBounded) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  ResultEvent r = good_result();
  r.time = -1.0;
  EXPECT_EQ(problem_of(r, dir), "/time: expected a non-negative number, found -1");
  r = good_result();
  r.wall_s = 1e300;
  EXPECT_EQ(problem_of(r, dir),
            "/wall_s: expected a finite number of magnitude < 1e+100, found 1e+300");
  r = good_result();
  r.strain = -0.5;  // a strain may be negative
  EXPECT_EQ(problem_of(r, dir), "(accepted)");
  r.strain = std::numeric_limits<double>::infinity();
  EXPECT_EQ(problem_of(r, dir),
            "/strain: expected a finite number of magnitude < 1e+100, found inf");
}

TEST(ResultCheck, StatisticsMustBeBoundedAndTheirSpreadsNonNegative) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  ResultEvent r = good_result();
  r.stats["mu"].mean = -1e300;
  EXPECT_EQ(problem_of(r, dir),
            "/stats/mu/mean: expected a finite number of magnitude < 1e+100, found -1e+300");
  r = good_result();
  r.stats["mu"].var = -1;
  EXPECT_EQ(problem_of(r, dir), "/stats/mu/var: expected a finite non-negative number, found -1");
  r = good_result();
  r.stats["mu"].err = -0.001;
  EXPECT_EQ(problem_of(r, dir),
            "/stats/mu/err: expected a finite non-negative number, found -0.001");
  r = good_result();
  r.stats["mu"].n_eff = std::nan("");
  EXPECT_EQ(problem_of(r, dir),
            "/stats/mu/n_eff: expected a finite non-negative number, found nan");
  r = good_result();
  r.stats["phi"] = ResultStat{};  // all null: accepted
  EXPECT_EQ(problem_of(r, dir), "(accepted)");
}

TEST(ResultCheck, TheSeriesFileMustBeInsideTheJobDirectory) {
  JobDir dir;
  dir.write("series.csv", kGoodSeries);
  ResultEvent r = good_result();
  r.series_file = "../../etc/passwd";
  EXPECT_EQ(problem_of(r, dir),
            "/series_file: expected a path inside the job directory, found \"../../etc/passwd\"");
  r.series_file = "/etc/passwd";
  EXPECT_EQ(problem_of(r, dir),
            "/series_file: expected a path inside the job directory, found \"/etc/passwd\"");
  r.series_file = "";
  EXPECT_EQ(problem_of(r, dir),
            "/series_file: expected a path inside the job directory, found \"\"");
}

TEST(ResultCheck, TheSeriesMustBeCompleteAndTheResults) {
  JobDir dir;
  const std::string file = (dir.path() / "series.csv").string();
  EXPECT_EQ(problem_of(good_result(), dir),
            "/series_file: " + file + ": the series file is missing");
  dir.write("series.csv", "");
  EXPECT_EQ(problem_of(good_result(), dir),
            "/series_file: " + file + ": empty, expected a header line and 200 steps of samples");
  dir.write("series.csv", "step,mu\n0,0.1\n100,0.1\n20");
  EXPECT_EQ(problem_of(good_result(), dir),
            "/series_file: " + file + ": the last line is cut (no newline at the end of the file)");
  dir.write("series.csv", "step,mu\n0,0.1\n100,0.1\n");
  EXPECT_EQ(problem_of(good_result(), dir),
            "/series_file: " + file +
                ": last sample at step 100 of 2 rows, expected the result's steps 200 (the series "
                "is truncated or belongs to another run)");
  dir.write("series.csv", "step,mu\n0,0.1\n50,0.1\n100,0.1\n150,0.1\n200,0.1\n");
  EXPECT_EQ(
      problem_of(good_result(), dir),
      "/series_file: " + file + ": 5 rows, expected at most 3 for 200 steps sampled every 100");
}

TEST(ResultCheck, AFailedVerdictNeedsNoSeries) {
  JobDir dir;  // no series.csv
  ResultEvent r = good_result();
  r.status = Classification::failed;
  EXPECT_EQ(problem_of(r, dir), "(accepted)");
  r.steps = -1;  // but its values are still judged
  EXPECT_EQ(problem_of(r, dir), "/steps: expected a non-negative integer, found -1");
}

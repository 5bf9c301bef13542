// The job-status vocabulary (rheo/job_status.hpp): names, parsing and the two predicates.
#include <gtest/gtest.h>

#include "rheo/job_status.hpp"

using namespace rheo;

TEST(JobStatus, EveryStatusRoundTripsThroughItsStoredName) {
  const std::array<std::string_view, kJobStatusCount> expected{
      "pending",          "running",   "done",       "arrested",
      "non_simple_shear", "box_guard", "not_steady", "failed"};
  for (std::size_t i = 0; i < kJobStatusCount; ++i) {
    const JobStatus status = kJobStatuses[i];
    EXPECT_EQ(index_of(status), i);
    EXPECT_EQ(job_status_name(status), expected[i]);
    EXPECT_EQ(parse_job_status(expected[i]), status);
    EXPECT_EQ(to_string(status), std::string(expected[i]));
  }
}

TEST(JobStatus, OtherTextIsNoStatus) {
  EXPECT_EQ(parse_job_status(""), std::nullopt);
  EXPECT_EQ(parse_job_status("Done"), std::nullopt);
  EXPECT_EQ(parse_job_status("steady"), std::nullopt);
  EXPECT_EQ(job_status_names(),
            "pending, running, done, arrested, non_simple_shear, box_guard, not_steady or failed");
}

TEST(JobStatus, TerminalAndResultStatuses) {
  EXPECT_FALSE(is_terminal(JobStatus::pending));
  EXPECT_FALSE(is_terminal(JobStatus::running));
  EXPECT_TRUE(is_terminal(JobStatus::failed));
  EXPECT_FALSE(is_result_status(JobStatus::failed));
  EXPECT_FALSE(is_result_status(JobStatus::running));
  for (const JobStatus s : {JobStatus::done, JobStatus::arrested, JobStatus::non_simple_shear,
                            JobStatus::box_guard, JobStatus::not_steady}) {
    EXPECT_TRUE(is_terminal(s));
    EXPECT_TRUE(is_result_status(s));
  }
}

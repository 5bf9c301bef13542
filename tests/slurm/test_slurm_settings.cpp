// Backend settings, Slurm time syntax and the state -> retry policy table (no Slurm needed).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "rheo/slurm_executor.hpp"

namespace rheo {
namespace {

std::string error_of(const nlohmann::json& backend) {
  try {
    slurm_settings_from_json(backend);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(SlurmTime, ParsesEverySlurmForm) {
  EXPECT_EQ(parse_slurm_time("30").count(), 30 * 60);
  EXPECT_EQ(parse_slurm_time("05:30").count(), 5 * 60 + 30);
  EXPECT_EQ(parse_slurm_time("01:02:03").count(), 3600 + 120 + 3);
  EXPECT_EQ(parse_slurm_time("2-03").count(), (2 * 24 + 3) * 3600);
  EXPECT_EQ(parse_slurm_time("1-00:30").count(), 24 * 3600 + 30 * 60);
  EXPECT_EQ(parse_slurm_time("1-00:00:05").count(), 24 * 3600 + 5);
  EXPECT_THROW(parse_slurm_time(""), std::invalid_argument);
  EXPECT_THROW(parse_slurm_time("1:2:3:4"), std::invalid_argument);
  EXPECT_THROW(parse_slurm_time("ten"), std::invalid_argument);
}

TEST(SlurmTime, FormatsRoundingUpToMinutes) {
  EXPECT_EQ(format_slurm_time(std::chrono::seconds(60)), "00:01:00");
  EXPECT_EQ(format_slurm_time(std::chrono::seconds(61)), "00:02:00");
  EXPECT_EQ(format_slurm_time(std::chrono::hours(30)), "1-06:00:00");
}

TEST(SlurmSettings, ReadsTheCampaignBackendObject) {
  const auto backend = nlohmann::json::parse(R"({"slurm": {
      "partition": "short", "account": "granular", "qos": "normal", "extra_sbatch": ["--qos=normal"],
      "pack_max_seconds": 1800, "poll_interval_s": 2.5, "checkpoint_signal_lead_s": 120,
      "size_classes": [
        {"max_N": 5000, "time_limit": "00:30:00"},
        {"max_N": 100000, "time_limit": "2-00:00:00", "cores": 8, "mpi_ranks": 8}]}})");
  const SlurmSettings settings = slurm_settings_from_json(backend);
  EXPECT_EQ(settings.partition, "short");
  EXPECT_EQ(settings.account, "granular");
  EXPECT_EQ(settings.qos, "normal");
  ASSERT_EQ(settings.extra_sbatch.size(), 1u);
  EXPECT_EQ(settings.pack_max_seconds, 1800);
  EXPECT_DOUBLE_EQ(settings.poll_interval_s, 2.5);
  EXPECT_EQ(settings.checkpoint_signal_lead_s, 120);
  ASSERT_EQ(settings.size_classes.size(), 2u);
  EXPECT_EQ(settings.size_class_for(1000).time_limit, "00:30:00");
  EXPECT_EQ(settings.size_class_for(1000).mpi_ranks, 1);
  EXPECT_EQ(settings.size_class_for(5001).mpi_ranks, 8);
  EXPECT_EQ(settings.size_class_for(10'000'000).mpi_ranks, 8);  // above every class: the last
}

TEST(SlurmSettings, EmptyBackendGivesDefaults) {
  const SlurmSettings settings = slurm_settings_from_json(nlohmann::json::object());
  EXPECT_TRUE(settings.partition.empty());
  EXPECT_EQ(settings.size_class_for(100).time_limit, "01:00:00");
  EXPECT_EQ(settings.size_class_for(100).mpi_ranks, 1);
}

TEST(SlurmSettings, ErrorsNameTheField) {
  EXPECT_EQ(error_of({{"slurm", {{"partiton", "x"}}}})
                .rfind("/backend/slurm/partiton: unknown setting", 0),
            0u);
  EXPECT_NE(error_of({{"slurm", {{"size_classes", {{{"max_N", 10}, {"time_limit", "soon"}}}}}}})
                .find("/backend/slurm/size_classes/0/time_limit: not a Slurm time limit"),
            std::string::npos);
  EXPECT_NE(
      error_of({{"slurm", {{"size_classes", {{{"max_N", 10}, {"mpi_ranks", 4}, {"cores", 2}}}}}}})
          .find("size_classes/0/mpi_ranks: must be <= cores (2), found 4"),
      std::string::npos);
  EXPECT_NE(
      error_of({{"slurm", {{"size_classes", {{{"max_N", 100}}, {{"max_N", 50}}}}}}})
          .find("size_classes/1/max_N: must be > max_N of the previous class (100), found 50"),
      std::string::npos);
  EXPECT_NE(error_of({{"slurm",
                       {{"checkpoint_signal_lead_s", 600},
                        {"size_classes", {{{"max_N", 10}, {"time_limit", "00:05:00"}}}}}}})
                .find("checkpoint_signal_lead_s: must be shorter than size_classes/0/time_limit"),
            std::string::npos);
  EXPECT_NE(error_of({{"slurm", {{"extra_sbatch", {"qos=x"}}}}})
                .find("extra_sbatch/0: must be an sbatch option starting with '-'"),
            std::string::npos);
}

// A campaign hears of every mistake at once, not only of the first.
TEST(SlurmSettings, EveryIssueIsReported) {
  try {
    backend_settings_from_json(
        {{"local", {{"max_attempts", 0}}},
         {"slurm", {{"partition", 5}, {"size_classes", {{{"max_N", 100}}, {{"max_N", 50}}}}}}});
    FAIL() << "no error";
  } catch (const BackendSettingsError& error) {
    std::vector<std::string> where;
    for (const auto& issue : error.issues()) where.push_back(issue.where);
    EXPECT_EQ(where,
              (std::vector<std::string>{"/backend/local/max_attempts", "/backend/slurm/partition",
                                        "/backend/slurm/size_classes/1/max_N"}));
  }
}

TEST(SlurmSettings, LocalSettingsAreReadToo) {
  const auto settings = backend_settings_from_json(
      {{"local", {{"job_timeout_s", 0.5}, {"max_attempts", 1}, {"retry_backoff_s", 30}}}});
  EXPECT_EQ(settings.local.job_timeout, std::chrono::seconds(1));  // rounded up
  EXPECT_EQ(settings.local.max_attempts, 1);
  EXPECT_EQ(settings.local.retry_backoff, std::chrono::milliseconds(30000));
  EXPECT_EQ(backend_settings_from_json(nlohmann::json::object()).local, LocalSettings{});
}

TEST(SlurmSettings, EveryStateMustFitASizeClass) {
  const auto settings = slurm_settings_from_json(
      {{"slurm", {{"size_classes", {{{"max_N", 3000}, {"time_limit", "01:00:00"}}}}}}});
  EXPECT_EQ(size_class_issue(settings, 3000), std::nullopt);
  EXPECT_EQ(size_class_issue(settings, 3001),
            "must be <= the largest Slurm size class max_N (3000 in "
            "/backend/slurm/size_classes), found 3001");
  EXPECT_EQ(size_class_issue(SlurmSettings{}, 1'000'000), std::nullopt);  // no classes
}

TEST(SlurmStates, RetryPolicyPerState) {
  EXPECT_EQ(outcome_for_slurm_state("TIMEOUT", "00:05:00").reason,
            "Slurm TIMEOUT (time limit 00:05:00)");
  for (const char* transient : {"TIMEOUT", "CANCELLED", "PREEMPTED", "NODE_FAIL", "BOOT_FAIL"})
    EXPECT_TRUE(outcome_for_slurm_state(transient, "1").transient) << transient;
  for (const char* final_state : {"OUT_OF_MEMORY", "FAILED", "DEADLINE"})
    EXPECT_FALSE(outcome_for_slurm_state(final_state, "1").transient) << final_state;
  EXPECT_FALSE(is_terminal_slurm_state("PENDING"));
  EXPECT_FALSE(is_terminal_slurm_state("RUNNING"));
  EXPECT_FALSE(is_terminal_slurm_state("COMPLETING"));
  EXPECT_FALSE(is_terminal_slurm_state(""));
  EXPECT_TRUE(is_terminal_slurm_state("COMPLETED"));
  EXPECT_TRUE(is_terminal_slurm_state("OUT_OF_MEMORY"));
}

TEST(SlurmCapabilities, TheClusterTimesJobsStartsRanksAndSizesTheirAllocations) {
  SlurmSettings settings;
  settings.max_queued_cores = 8;  // no sinfo needed
  const SlurmExecutor plain(settings);
  EXPECT_TRUE(plain.capabilities().enforces_time_limit);
  EXPECT_TRUE(plain.capabilities().launches_mpi_ranks);
  EXPECT_EQ(plain.cores_for(100000, 1), 1);
  EXPECT_EQ(plain.cores_for(100000, 4), 4);

  settings.size_classes = {{.max_N = 20000, .time_limit = "10", .cores = 2, .mpi_ranks = 1},
                           {.max_N = 1000, .time_limit = "10", .cores = 1, .mpi_ranks = 1},
                           {.max_N = 100000, .time_limit = "60", .cores = 8, .mpi_ranks = 8}};
  const SlurmExecutor classed(settings);
  EXPECT_EQ(classed.cores_for(1000, 1), 1);
  EXPECT_EQ(classed.cores_for(1001, 1), 2);
  EXPECT_EQ(classed.cores_for(50000, 1), 8);   // the class's allocation, whatever JOB.json asks
  EXPECT_EQ(classed.cores_for(500000, 1), 8);  // above every class: the last one
}

}  // namespace
}  // namespace rheo

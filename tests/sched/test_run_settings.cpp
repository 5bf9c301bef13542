// `rheosweep run` honours the campaign's backend.local settings (docs/campaigns.md), and the
// command line wins over them. The real executable, the real Store, the fake worker.
#include <gtest/gtest.h>

#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

/// One state P=1e-4 N=300 with MU_EXT values and the given backend.local object.
void write_campaign_with_local(Sweep& s, const std::vector<double>& mu_ext,
                               const nlohmann::json& local) {
  const nlohmann::json doc = {{"name", "test"},
                              {"seed", 11},
                              {"run", {{"min_steps", 1000}, {"max_steps", 2000}}},
                              {"states", {{{"P", 1e-4}, {"N", 300}, {"mu_ext", mu_ext}}}},
                              {"backend", {{"local", local}}}};
  std::ofstream(s.campaign) << doc.dump(2);
}

std::vector<std::string> run_args(const Sweep& s, std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"run",         s.campaign.string(), "--db",
                                s.db.string(), "--worker",          RHEO_FAKE_WORKER};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

}  // namespace

// The bug of issue 9: backend.local.max_attempts was accepted and ignored.
TEST(RunSettings, CampaignMaxAttemptsOfOneGivesUpAfterTheFirstCrash) {
  Sweep s;
  write_campaign_with_local(s, {0.1}, {{"max_attempts", 1}, {"retry_backoff_s", 0}});
  s.env["RHEO_FAKE_MODE"] = "crash-once";
  std::string out, err;
  EXPECT_EQ(s.run(run_args(s), &out, &err), 1) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 1) << err;
  EXPECT_EQ(s.rows("SELECT status FROM runs")[0][0], "failed");
  EXPECT_NE(s.rows("SELECT message FROM jobs")[0][0].get<std::string>().find(
                "gave up after 1 failed attempt"),
            std::string::npos);
}

TEST(RunSettings, TheCommandLineWinsOverTheCampaign) {
  Sweep s;
  write_campaign_with_local(s, {0.1}, {{"max_attempts", 1}, {"retry_backoff_s", 0}});
  s.env["RHEO_FAKE_MODE"] = "crash-once";
  std::string out, err;
  EXPECT_EQ(s.run(run_args(s, {"--max-attempts", "2"}), &out, &err), 0) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 2) << err;
  EXPECT_EQ(s.rows("SELECT status FROM runs")[0][0], "done");
}

TEST(RunSettings, CampaignJobTimeoutStopsAHangingWorker) {
  Sweep s;
  write_campaign_with_local(s, {0.1}, {{"job_timeout_s", 0.5}});
  s.env["RHEO_FAKE_MODE"] = "hang";
  std::string out, err;
  EXPECT_EQ(s.run(run_args(s, {"--kill-grace", "1"}), &out, &err, 30s), 1) << err;
  EXPECT_EQ(s.rows("SELECT outcome FROM attempts")[0][0], "timeout") << err;
}

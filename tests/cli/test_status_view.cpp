// `rheosweep status` output from a typed StatusSummary: the text and the --json document.
#include <gtest/gtest.h>

#include <sstream>

#include "status_view.hpp"

using namespace rheo;

namespace {

StatusSummary example() {
  StatusSummary s;
  s.schema_version = 2;
  StatusSummary::Campaign& c = s.campaigns.emplace_back();
  c.campaign_id = 1;
  c.name = "paper";
  c.file = "paper.json";
  c.updated_at = "2026-01-05T10:00:00Z";
  c.jobs = 4;
  c.dropped_jobs = 2;
  c.left = 1;
  c.counts[JobStatus::running] = 1;
  c.counts[JobStatus::done] = 1;
  c.counts[JobStatus::failed] = 2;
  StatusSummary::State state{0, 1e-4, 300, 4, c.counts};
  c.states.push_back(state);
  c.running.push_back({7, "00000000000000aa", 1e-4, 300, 0.2, 0, "2026-01-05T10:00:01Z", "node1",
                       4242, "local", "", 20000});
  c.failures.push_back({"00000000000000bb", 1e-4, 300, 0.5, 1, 3, "ERROR: Lost atoms"});
  c.failures.push_back({"00000000000000cc", 1e-4, 300, 0.6, 0, 1, ""});
  s.total_jobs = 6;
  s.total_counts = c.counts;
  s.total_counts[JobStatus::done] = 3;
  return s;
}

}  // namespace

TEST(StatusView, TextHasCountsTableRunningAndEachFailureWithItsReason) {
  std::ostringstream out;
  cli::print_status(example(), "sweep.db", out);
  EXPECT_EQ(out.str(),
            "campaign \"paper\": 4 jobs, 1 running, 1 done, 2 failed (2 earlier jobs no longer in "
            "the campaign are kept)\n"
            "     P    N  jobs  pending  running  done  arrested  non_simple_shear  box_guard  "
            "not_steady  failed\n"
            "------  ---  ----  -------  -------  ----  --------  ----------------  ---------  "
            "----------  ------\n"
            "0.0001  300     4        0        1     1         0                 0          0  "
            "         0       2\n"
            "running:\n"
            "  00000000000000aa P=0.0001 N=300 mu_ext=0.2 pid 4242 on node1 since "
            "2026-01-05T10:00:01Z\n"
            "failures:\n"
            "  00000000000000bb P=0.0001 N=300 mu_ext=0.5 r=1: ERROR: Lost atoms\n"
            "  00000000000000cc P=0.0001 N=300 mu_ext=0.6 r=0: (no reason recorded)\n");
}

TEST(StatusView, AnEmptyDatabaseSaysSo) {
  std::ostringstream out;
  cli::print_status(StatusSummary{}, "sweep.db", out);
  EXPECT_EQ(out.str(), "sweep.db: no campaign has been run\n");
}

TEST(StatusView, JsonIsTheDocumentOfTheDatabaseDocs) {
  const nlohmann::json doc = cli::status_to_json(example());
  EXPECT_EQ(doc["schema_version"], 2);
  const auto& c = doc["campaigns"][0];
  EXPECT_EQ(c["name"], "paper");
  EXPECT_EQ(c["dropped_jobs"], 2);
  EXPECT_EQ(c["left"], 1);
  EXPECT_EQ(c["counts"], nlohmann::json({{"pending", 0},
                                         {"running", 1},
                                         {"done", 1},
                                         {"arrested", 0},
                                         {"non_simple_shear", 0},
                                         {"box_guard", 0},
                                         {"not_steady", 0},
                                         {"failed", 2}}));
  EXPECT_EQ(c["states"][0]["counts"], c["counts"]);
  EXPECT_EQ(c["running"][0]["last_checkpoint_step"], 20000);
  EXPECT_EQ(c["running"][0]["host"], "node1");
  EXPECT_EQ(c["failures"][0]["reason"], "ERROR: Lost atoms");
  EXPECT_EQ(c["failures"][0]["attempts"], 3);
  EXPECT_EQ(c["failures"][1]["realization"], 0);
  EXPECT_EQ(doc["totals"]["jobs"], 6);
  EXPECT_EQ(doc["totals"]["counts"]["done"], 3);

  StatusSummary idle = example();
  idle.campaigns[0].running[0].last_checkpoint_step.reset();
  EXPECT_TRUE(
      cli::status_to_json(idle)["campaigns"][0]["running"][0]["last_checkpoint_step"].is_null());
}

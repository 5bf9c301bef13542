// End to end with the REAL worker (LAMMPS): a tiny campaign through `rheosweep run`.
#include <gtest/gtest.h>

#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

TEST(EndToEnd, TinyCampaignWithTheRealWorker) {
  Sweep s;
  nlohmann::json doc = {{"name", "e2e"},
                        {"seed", 5},
                        {"realizations", 1},
                        {"run",
                         {{"min_steps", 2000},
                          {"max_steps", 4000},
                          {"sample_interval", 50},
                          {"checkpoint_interval", 2000}}},
                        {"states", {{{"P", 1e-3}, {"N", 300}, {"mu_ext", {0.2, 0.4}}}}}};
  std::ofstream(s.campaign) << doc.dump(2);

  std::string out, err;
  const int rc = s.run({"run", s.campaign.string(), "--db", s.db.string(), "-j", "2", "--worker",
                        RHEOSWEEP_WORKER_EXE},
                       &out, &err, 300s);
  ASSERT_EQ(rc, 0) << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE status IN ('done', 'arrested', "
                     "'non_simple_shear', 'box_guard', 'not_steady')"),
            2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE analysis_version = 2"), 2);
  EXPECT_GT(s.scalar("SELECT count(*) FROM samples"), 40);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'result' AND exit_code = 0"),
            2);
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE worker LIKE 'rheosweep-worker%'"), 2)
      << "hello event recorded";
  for (const auto& row : s.rows("SELECT job_dir FROM jobs")) {
    const fs::path dir = row[0].get<std::string>();
    EXPECT_TRUE(fs::exists(dir / "result.json")) << dir;
    // One copy: the series is in the database, the job directory keeps no second one, and
    // LAMMPS's log is compressed.
    EXPECT_FALSE(fs::exists(dir / "series.csv")) << dir;
    EXPECT_FALSE(fs::exists(dir / "log.lammps")) << dir;
    EXPECT_EQ(read_file(dir / "log.lammps.zst").substr(0, 4), std::string("\x28\xb5\x2f\xfd"))
        << dir;
    EXPECT_TRUE(fs::exists(dir / "worker.stderr")) << dir;
    EXPECT_FALSE(fs::exists(dir / "protocol-garbage.log"))
        << read_file(dir / "protocol-garbage.log");
  }
  // The mu column of runs carries a steady-state mean.
  EXPECT_EQ(s.scalar("SELECT count(*) FROM runs WHERE mu IS NOT NULL"), 2);

  // Running it again runs nothing.
  ASSERT_EQ(
      s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEOSWEEP_WORKER_EXE},
            &out, &err, 60s),
      0)
      << err;
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts"), 2);
}

TEST(EndToEnd, RealWorkerCheckpointsOnSigintAndResumes) {
  Sweep s;
  nlohmann::json doc = {{"name", "e2e-resume"},
                        {"seed", 9},
                        {"realizations", 1},
                        {"run",
                         {{"min_steps", 30000},
                          {"max_steps", 30000},
                          {"sample_interval", 100},
                          {"checkpoint_interval", 0}}},
                        {"states", {{{"P", 1e-3}, {"N", 300}, {"mu_ext", {0.3}}}}}};
  std::ofstream(s.campaign) << doc.dump(2);
  std::vector<std::string> args{"run",      s.campaign.string(), "--db", s.db.string(), "-j", "1",
                                "--worker", RHEOSWEEP_WORKER_EXE};
  auto first = s.start(args);
  // Until the worker has said hello (it is running LAMMPS), then SIGINT the orchestrator.
  s.wait_for(
      "SELECT count(*) FROM attempts WHERE worker IS NOT NULL AND "
      "worker <> ''",
      1, 60s);
  std::this_thread::sleep_for(300ms);
  first->signal(SIGINT);
  auto rc = first->wait(60s);
  ASSERT_TRUE(rc);
  if (*rc == 0) GTEST_SKIP() << "the run finished before the signal arrived";
  ASSERT_EQ(*rc, 130) << first->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM attempts WHERE outcome = 'checkpointed' AND "
                     "exit_code = 75"),
            1)
      << first->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM jobs WHERE status = 'pending' AND "
                     "last_checkpoint_step > 0"),
            1);

  auto second = s.start(args);
  ASSERT_EQ(second->wait(300s), 0) << second->err();
  EXPECT_EQ(s.scalar("SELECT count(*) FROM results"), 1);
  const fs::path dir = s.rows("SELECT job_dir FROM jobs")[0][0].get<std::string>();
  EXPECT_NE(read_file(dir / "worker.stderr").find("attempt 1 (resume)"), std::string::npos);
  // The imported series has every sample once: 30000 / 100 steps.
  EXPECT_EQ(s.scalar("SELECT count(DISTINCT step) FROM samples"),
            s.scalar("SELECT count(*) FROM samples"));
  EXPECT_EQ(s.scalar("SELECT max(step) FROM samples"), 30000);
}

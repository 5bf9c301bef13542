// What `rheosweep status` and `rheosweep plan` print, end to end: the real executable, the real
// Store and the fake worker.
#include <gtest/gtest.h>

#include <sstream>

#include "rheo/local_executor.hpp"
#include "support/cli_harness.hpp"

using namespace rheo;
using namespace rheo::testing;
using namespace std::chrono_literals;

namespace {

/// The lines of TEXT that contain NEEDLE.
std::vector<std::string> lines_with(const std::string& text, const std::string& needle) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.find(needle) != std::string::npos) out.push_back(line);
  }
  return out;
}

}  // namespace

// The bug of issue 9: the store wrote the failure's `reason`, the CLI read `message`, so every
// failure was listed with an empty reason.
TEST(CliText, StatusListsEveryFailedJobWithItsReason) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3});
  s.env["RHEO_FAKE_MODES"] = R"({"0.2":"fail","0.3":"badspec"})";
  std::string out, err;
  ASSERT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER,
                   "-j", "1"},
                  &out, &err),
            1)
      << err;

  ASSERT_EQ(s.run({"status", "--db", s.db.string()}, &out, &err), 0) << err;
  EXPECT_EQ(lines_with(out, "campaign \"test\""),
            std::vector<std::string>{"campaign \"test\": 3 jobs, 1 done, 2 failed"})
      << out;
  const auto failures = out.substr(out.find("failures:\n"));
  const auto fail_line = lines_with(failures, "mu_ext=0.2 r=0: ");
  ASSERT_EQ(fail_line.size(), 1u) << out;
  EXPECT_NE(fail_line[0].find("Lost atoms: original 300 current 299"), std::string::npos) << out;
  const auto badspec_line = lines_with(failures, "mu_ext=0.3 r=0: ");
  ASSERT_EQ(badspec_line.size(), 1u) << out;
  EXPECT_NE(badspec_line[0].find("exit code 2"), std::string::npos) << out;

  // The same reasons in the JSON document.
  ASSERT_EQ(s.run({"status", "--db", s.db.string(), "--json"}, &out, &err), 0) << err;
  const auto doc = nlohmann::json::parse(out);
  const auto& listed = doc["campaigns"][0]["failures"];
  ASSERT_EQ(listed.size(), 2u) << out;
  EXPECT_NE(listed[0]["reason"].get<std::string>().find("Lost atoms"), std::string::npos) << out;
  EXPECT_FALSE(listed[1]["reason"].get<std::string>().empty()) << out;
  EXPECT_EQ(doc["campaigns"][0]["counts"]["failed"], 2);
}

TEST(CliText, StatusTableHasOneRowPerStateAndAColumnPerStatus) {
  Sweep s;
  s.write_campaign({0.1, 0.2});
  std::string out, err;
  ASSERT_EQ(s.run({"run", s.campaign.string(), "--db", s.db.string(), "--worker", RHEO_FAKE_WORKER},
                  &out, &err),
            0)
      << err;
  ASSERT_EQ(s.run({"status", "--db", s.db.string()}, &out, &err), 0) << err;
  const std::string table =
      "campaign \"test\": 2 jobs, 2 done\n"
      "     P    N  jobs  pending  running  done  arrested  non_simple_shear  box_guard  "
      "not_steady  failed\n"
      "------  ---  ----  -------  -------  ----  --------  ----------------  ---------  "
      "----------  ------\n"
      "0.0001  300     2        0        0     2         0                 0          0  "
      "         0       0\n";
  EXPECT_EQ(out.substr(0, table.size()), table);
  // Then the cost model's line (its speed is measured on the fake runs, so not compared).
  EXPECT_EQ(out.substr(table.size()).rfind("remaining: 0 jobs, about 0 core-seconds", 0), 0u)
      << out;
  EXPECT_NE(out.find("particle-steps per core-second from 2 finished runs\n"), std::string::npos)
      << out;
}

TEST(CliText, PlanPrintsAStateTableAndTheTotals) {
  Sweep s;
  s.write_campaign({0.1, 0.2, 0.3}, 3);
  std::string out, err;
  ASSERT_EQ(s.run({"plan", s.campaign.string(), "--db", s.db.string()}, &out, &err), 0) << err;
  EXPECT_EQ(out,
            "campaign \"test\" (" + s.campaign.string() +
                ")\n"
                "state       P    N  mu_ext       ranks  max_steps  jobs     cost\n"
                "-----  ------  ---  -----------  -----  ---------  ----  -------\n"
                "    0  0.0001  300  0.1,0.2,0.3      1       2000     9  5.4e+06\n"
                "1 states, 3 realizations: 9 simulations; estimated cost 5.4e+06 particle-steps "
                "(at most 0.0 core-minutes)\n"
                "remaining: 9 jobs, about 1 core-seconds (at most 1 core-seconds), ETA under 1 "
                "min on " +
                std::to_string(hardware_cores()) +
                " cores; 8e+06 particle-steps per core-second (default: no finished run yet)\n"
                "against " +
                s.db.string() +
                ": 9 new, 0 finished, 0 to re-run (failed), 0 to resume; `run` would start 9\n");
}

// Expansion of valid campaigns: states from every form, parameter layering, job order, plan.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "rheo/campaign.hpp"

namespace {

using nlohmann::json;

const std::filesystem::path kGood = std::filesystem::path(RHEO_CAMPAIGN_TEST_DATA) / "good";

rheo::Campaign parse(const std::string& text) {
  return rheo::campaign_from_text(text, "inline");
}

const rheo::CampaignState& state_at(const rheo::Campaign& c, double P, std::int64_t N) {
  for (const auto& s : c.states) {
    if (s.P == P && s.N == N) return s;
  }
  throw std::runtime_error("no state P=" + std::to_string(P) + " N=" + std::to_string(N));
}

TEST(CampaignExpansion, MinimalCampaignTakesThePapersDefaults) {
  const auto c = parse(R"({"name": "minimal", "seed": 3,
                           "states": [{"P": 1e-3, "N": 300, "mu_ext": [0.2, 0.1]}]})");
  EXPECT_EQ(c.name, "minimal");
  EXPECT_EQ(c.seed, 3U);
  EXPECT_EQ(c.realizations, 1);
  EXPECT_EQ(c.backend, json::object());
  ASSERT_EQ(c.states.size(), 1U);
  EXPECT_EQ(c.states[0].mu_ext, (std::vector<double>{0.1, 0.2}));  // sorted
  EXPECT_EQ(c.states[0].protocol, rheo::ProtocolParams{});
  EXPECT_EQ(c.states[0].run, rheo::RunParams{});
  EXPECT_EQ(c.states[0].mpi_ranks, 1);
  EXPECT_EQ(c.states[0].where, "/states/0");
  ASSERT_EQ(c.jobs.size(), 2U);
  EXPECT_EQ(c.jobs[0].spec.mu_ext, 0.1);
  EXPECT_EQ(c.jobs[1].spec.mu_ext, 0.2);
  for (const auto& job : c.jobs) {
    EXPECT_EQ(job.spec.job_id, job.job_id);
    EXPECT_TRUE(job.spec.job_dir.empty());
    EXPECT_EQ(job.spec.N, 300);
    EXPECT_EQ(job.spec.P, 1e-3);
    EXPECT_DOUBLE_EQ(job.cost, 300.0 * 1e6);
  }
}

TEST(CampaignExpansion, JobsAreInStateMuExtRealizationOrder) {
  const auto c = parse(R"({"name": "order", "seed": 3, "realizations": 3,
      "states": [{"P": 1e-3, "N": 300, "mu_ext": [0.1, 0.2]},
                 {"P": 1e-2, "N": 1000, "mu_ext": [0.3]}]})");
  ASSERT_EQ(c.jobs.size(), 9U);
  std::vector<std::tuple<std::size_t, double, int>> order;
  for (const auto& job : c.jobs)
    order.emplace_back(job.state_index, job.spec.mu_ext, job.realization);
  const std::vector<std::tuple<std::size_t, double, int>> expected = {
      {0, 0.1, 0}, {0, 0.1, 1}, {0, 0.1, 2}, {0, 0.2, 0}, {0, 0.2, 1},
      {0, 0.2, 2}, {1, 0.3, 0}, {1, 0.3, 1}, {1, 0.3, 2}};
  EXPECT_EQ(order, expected);
}

TEST(CampaignExpansion, LayeredFileExpandsEveryForm) {
  const auto c = rheo::load_campaign(kGood / "layered.json");
  EXPECT_EQ(c.file, kGood / "layered.json");
  // 2 explicit states first, then the 2 x 2 grid in P-major order.
  ASSERT_EQ(c.states.size(), 6U);
  EXPECT_EQ(c.states[0].where, "/states/0");
  EXPECT_EQ(c.states[1].where, "/states/1");
  EXPECT_EQ(c.states[2].P, 1e-3);
  EXPECT_EQ(c.states[2].N, 300);
  EXPECT_EQ(c.states[3].P, 1e-3);
  EXPECT_EQ(c.states[3].N, 1000);
  EXPECT_EQ(c.states[5].where, "/grid");

  // Linear range, inclusive, and a log range rounded to 6 significant digits.
  EXPECT_EQ(c.states[0].mu_ext, (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5}));
  EXPECT_EQ(c.states[1].mu_ext, (std::vector<double>{0.1, 0.215443, 0.464159, 1.0}));
  EXPECT_EQ(c.states[2].mu_ext, (std::vector<double>{0.1, 0.2, 0.3}));

  // Layering: defaults < campaign < overrides (in order) < grid/state.
  const auto& s0 = c.states[0];  // P=1e-4 N=1000: both overrides match; own max_steps wins
  EXPECT_EQ(s0.protocol.dt, 0.01);
  EXPECT_EQ(s0.protocol.ptemp, 2.0);
  EXPECT_EQ(s0.run.max_steps, 800000000);
  EXPECT_EQ(s0.run.sample_interval, 500);
  EXPECT_EQ(s0.run.min_steps, 10000);
  EXPECT_EQ(s0.run.steady.plateau_levels, 4);
  EXPECT_EQ(s0.run.steady.min_steady_samples, rheo::SteadyCriteria{}.min_steady_samples);
  EXPECT_EQ(s0.mpi_ranks, 2);    // own beats the N=1000 override
  const auto& s1 = c.states[1];  // P=1e-5 N=3000: first override only
  EXPECT_EQ(s1.run.max_steps, 4000000);
  EXPECT_EQ(s1.protocol.Pdamp, 2.256);
  EXPECT_EQ(s1.protocol.ptemp, 1.0);
  EXPECT_EQ(s1.mpi_ranks, 1);
  const auto& g = state_at(c, 1e-2, 1000);  // grid state, N=1000 override
  EXPECT_EQ(g.mpi_ranks, 4);
  EXPECT_EQ(g.protocol.ptemp, 2.0);
  EXPECT_EQ(g.run.max_steps, 200000);
  EXPECT_EQ(state_at(c, 1e-2, 300).mpi_ranks, 1);

  EXPECT_EQ(c.jobs.size(), 2U * (5 + 4 + 4 * 3));
  for (const auto& job : c.jobs) {
    const auto& state = c.states[job.state_index];
    EXPECT_EQ(job.spec.mpi_ranks, state.mpi_ranks);
    EXPECT_EQ(job.spec.run, state.run);
    EXPECT_EQ(job.spec.protocol, state.protocol);
  }

  // The backend section is kept as written for the executors.
  EXPECT_EQ(c.backend.at("slurm").at("partition"), "compute");
  EXPECT_EQ(c.backend.at("slurm").at("size_classes").size(), 2U);
  EXPECT_EQ(c.backend.at("local").at("max_attempts"), 3);
  // ... and read once into typed settings for the runner and the executors.
  EXPECT_EQ(c.settings.local.max_attempts, 3);
  EXPECT_EQ(c.settings.slurm.partition, "compute");
  ASSERT_EQ(c.settings.slurm.size_classes.size(), 2U);
  EXPECT_EQ(c.document.at("name"), "layered");
}

TEST(CampaignExpansion, JobSpecsRoundTripThroughTheJobSchema) {
  const auto c = rheo::load_campaign(kGood / "layered.json");
  for (const auto& job : c.jobs) {
    rheo::JobSpec spec = job.spec;
    spec.job_dir = "/tmp/jobs/" + job.job_id;
    const rheo::JobSpec back = rheo::job_spec_from_json(rheo::to_json(spec));
    EXPECT_EQ(back.N, spec.N);
    EXPECT_EQ(back.P, spec.P);
    EXPECT_EQ(back.mu_ext, spec.mu_ext);
    EXPECT_EQ(back.seed, spec.seed);
    EXPECT_EQ(back.run, spec.run);
    EXPECT_EQ(back.protocol, spec.protocol);
    EXPECT_EQ(back.mpi_ranks, spec.mpi_ranks);
  }
}

TEST(CampaignExpansion, GridAsListOfGrids) {
  const auto c = parse(R"({"name": "grids", "seed": 1, "grid": [
      {"P": [1e-3], "N": [300, 1000], "mu_ext": [0.1, 0.2]},
      {"P": [1e-4], "N": [300], "mu_ext": [0.3], "run": {"max_steps": 5e6}}]})");
  ASSERT_EQ(c.states.size(), 3U);
  EXPECT_EQ(c.states[2].where, "/grid/1");
  EXPECT_EQ(c.states[2].run.max_steps, 5000000);
  EXPECT_EQ(c.states[0].run.max_steps, rheo::RunParams{}.max_steps);
  EXPECT_EQ(c.jobs.size(), 5U);
}

TEST(CampaignExpansion, SchemaKeysMatchTheJobSpecCodec) {
  // The campaign schema must accept exactly the protocol and run keys that job_spec knows.
  const auto schema =
      json::parse(std::ifstream(std::string(RHEO_SOURCE_DIR) + "/schemas/campaign.schema.json"));
  auto keys = [](const json& object) {
    std::set<std::string> out;
    for (const auto& [key, unused] : object.items()) out.insert(key);
    return out;
  };
  const auto& defs = schema.at("definitions");
  EXPECT_EQ(keys(defs.at("protocol").at("properties")),
            keys(rheo::to_json(rheo::ProtocolParams{})));
  const json run = rheo::to_json(rheo::RunParams{});
  EXPECT_EQ(keys(defs.at("run").at("properties")), keys(run));
  EXPECT_EQ(keys(defs.at("steady").at("properties")), keys(run.at("steady")));
}

TEST(PlanSummary, CountsJobsAndCostPerState) {
  const auto c = parse(R"({"name": "plan", "seed": 1, "realizations": 2,
      "run": {"max_steps": 1e5},
      "states": [{"P": 1e-3, "N": 300, "mu_ext": [0.1, 0.2]},
                 {"P": 1e-2, "N": 1000, "mu_ext": [0.3], "mpi_ranks": 2}]})");
  const json plan = rheo::plan_summary(c);
  EXPECT_EQ(plan.at("campaign"), "plan");
  EXPECT_EQ(plan.at("total_states"), 2);
  EXPECT_EQ(plan.at("total_jobs"), 6);
  EXPECT_DOUBLE_EQ(plan.at("total_cost").get<double>(), 4 * 300 * 1e5 + 2 * 1000 * 1e5);
  EXPECT_DOUBLE_EQ(plan.at("core_hours_upper_bound").get<double>(),
                   (4 * 300 * 1e5 + 2 * 1000 * 1e5) / rheo::kParticleStepsPerCoreSecond / 3600);
  ASSERT_EQ(plan.at("states").size(), 2U);
  const json& second = plan.at("states").at(1);
  EXPECT_EQ(second.at("jobs"), 2);
  EXPECT_EQ(second.at("N"), 1000);
  EXPECT_EQ(second.at("mpi_ranks"), 2);
  EXPECT_EQ(second.at("mu_ext"), json::array({0.3}));
  EXPECT_DOUBLE_EQ(second.at("cost").get<double>(), 2 * 1000 * 1e5);
}

}  // namespace

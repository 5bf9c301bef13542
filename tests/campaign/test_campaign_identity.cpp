// Job identity and seeds: what the store relies on to resume and to add jobs incrementally.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <regex>
#include <set>

#include "rheo/campaign.hpp"

namespace {

using nlohmann::json;

const json kBase = json::parse(R"({
  "name": "identity",
  "seed": 12345,
  "realizations": 3,
  "run": {"min_steps": 1e4, "max_steps": 1e5, "sample_interval": 100},
  "states": [
    {"P": 1e-3, "N": 300, "mu_ext": [0.1, 0.2, 0.3]},
    {"P": 1e-2, "N": 1000, "mu_ext": [0.15, 0.25]}
  ]
})");

rheo::Campaign expand(const json& doc) {
  return rheo::campaign_from_json(doc, "inline");
}

std::set<std::string> ids(const rheo::Campaign& c) {
  std::set<std::string> out;
  for (const auto& job : c.jobs) out.insert(job.job_id);
  return out;
}

std::map<std::string, std::uint32_t> seeds(const rheo::Campaign& c) {
  std::map<std::string, std::uint32_t> out;
  for (const auto& job : c.jobs) out[job.job_id] = job.spec.seed;
  return out;
}

std::set<std::string> difference(const std::set<std::string>& a, const std::set<std::string>& b) {
  std::set<std::string> out;
  std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::inserter(out, out.begin()));
  return out;
}

TEST(JobIdentity, SameCampaignTwiceGivesSameIdsAndSeeds) {
  const auto first = expand(kBase);
  const auto second = expand(kBase);
  ASSERT_EQ(first.jobs.size(), 15U);
  EXPECT_EQ(ids(first).size(), 15U);
  for (std::size_t i = 0; i < first.jobs.size(); ++i) {
    EXPECT_EQ(first.jobs[i].job_id, second.jobs[i].job_id);
    EXPECT_EQ(first.jobs[i].spec.seed, second.jobs[i].spec.seed);
    EXPECT_EQ(rheo::job_identity(first.jobs[i].spec), rheo::job_identity(second.jobs[i].spec));
  }
}

TEST(JobIdentity, IdsAreSixteenHexDigitsOfTheIdentity) {
  const auto c = expand(kBase);
  const std::regex hex("^[0-9a-f]{16}$");
  for (const auto& job : c.jobs) {
    EXPECT_TRUE(std::regex_match(job.job_id, hex)) << job.job_id;
    // The expansion's fast hash is the hash of the canonical document.
    EXPECT_EQ(rheo::job_id_from_identity(rheo::job_identity(job.spec)), job.job_id);
  }
}

TEST(JobIdentity, HashAndSeedAreStableAcrossBuilds) {
  // Changing either function orphans every job of every existing database: these values are
  // part of the on-disk contract.
  EXPECT_EQ(rheo::job_id_from_identity(json::object()), "968aff560c30f3e2");
  EXPECT_EQ(rheo::derive_seed(12345, 1e-3, 300, 0.1, 0), 2081634785U);
}

TEST(JobIdentity, SeedsAreInLammpsRangeAndDifferPerRealization) {
  const auto c = expand(kBase);
  std::map<std::pair<std::size_t, double>, std::set<std::uint32_t>> per_point;
  for (const auto& job : c.jobs) {
    EXPECT_GE(job.spec.seed, 1U);
    EXPECT_LE(job.spec.seed, 2147483647U);
    per_point[{job.state_index, job.spec.mu_ext}].insert(job.spec.seed);
  }
  for (const auto& [point, set] : per_point) EXPECT_EQ(set.size(), 3U);
}

TEST(JobIdentity, SeedDependsOnEveryCoordinate) {
  const std::uint32_t base = rheo::derive_seed(1, 1e-3, 300, 0.1, 0);
  EXPECT_NE(rheo::derive_seed(2, 1e-3, 300, 0.1, 0), base);
  EXPECT_NE(rheo::derive_seed(1, 1e-2, 300, 0.1, 0), base);
  EXPECT_NE(rheo::derive_seed(1, 1e-3, 301, 0.1, 0), base);
  EXPECT_NE(rheo::derive_seed(1, 1e-3, 300, 0.2, 0), base);
  EXPECT_NE(rheo::derive_seed(1, 1e-3, 300, 0.1, 1), base);
  EXPECT_NE(rheo::derive_seed(1, 1e-3, 300, 0.1, 0, 1), base);
  EXPECT_EQ(rheo::derive_seed(1, 1e-3, 300, 0.0, 0), rheo::derive_seed(1, 1e-3, 300, -0.0, 0));
}

TEST(JobIdentity, AddingMuExtValuesOnlyAddsJobs) {
  json more = kBase;
  more["states"][0]["mu_ext"] = {0.05, 0.1, 0.2, 0.3, 0.4};
  const auto before = expand(kBase);
  const auto after = expand(more);
  EXPECT_TRUE(difference(ids(before), ids(after)).empty());
  EXPECT_EQ(difference(ids(after), ids(before)).size(), 2U * 3U);
  const auto old_seeds = seeds(before);
  for (const auto& [id, seed] : seeds(after)) {
    if (old_seeds.count(id)) {
      EXPECT_EQ(old_seeds.at(id), seed);
    }
  }
}

TEST(JobIdentity, AddingStatesOnlyAddsJobs) {
  json more = kBase;
  more["states"].insert(more["states"].begin(), json{{"P", 1e-4}, {"N", 3000}, {"mu_ext", {0.2}}});
  more["grid"] = {{"P", {1e-5}}, {"N", {300, 1000}}, {"mu_ext", {0.3, 0.4}}};
  const auto before = expand(kBase);
  const auto after = expand(more);
  EXPECT_TRUE(difference(ids(before), ids(after)).empty());
  EXPECT_EQ(difference(ids(after), ids(before)).size(), (1U + 4U) * 3U);
}

TEST(JobIdentity, MoreRealizationsKeepTheFirstOnes) {
  json more = kBase;
  more["realizations"] = 5;
  const auto before = expand(kBase);
  const auto after = expand(more);
  EXPECT_TRUE(difference(ids(before), ids(after)).empty());
  EXPECT_EQ(after.jobs.size() - before.jobs.size(), 5U * 2U);
}

TEST(JobIdentity, ProtocolChangeChangesEveryAffectedJob) {
  json changed = kBase;
  changed["protocol"] = {{"ptemp", 2.0}};
  EXPECT_TRUE(difference(ids(expand(kBase)), ids(expand(changed))).size() == 15U);

  json one_state = kBase;
  one_state["states"][1]["protocol"] = {{"dt", 0.01}};
  const auto before = expand(kBase);
  const auto after = expand(one_state);
  const auto gone = difference(ids(before), ids(after));
  EXPECT_EQ(gone.size(), 2U * 3U);
  for (const auto& job : before.jobs) {
    EXPECT_EQ(gone.count(job.job_id) == 1, job.state_index == 1) << job.job_id;
  }
}

TEST(JobIdentity, PhysicsRunParametersChangeIds) {
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, json>>{{"min_steps", 2e4},
                                                 {"max_steps", 2e5},
                                                 {"sample_interval", 50},
                                                 {"arrest_shear_rate", 1e-8},
                                                 {"beta_threshold", 0.9},
                                                 {"min_box_height", 4.0},
                                                 {"arrest_window_time", 100.0},
                                                 {"arrest_min_phi", 0.55}}) {
    json changed = kBase;
    changed["run"][key] = value;
    EXPECT_TRUE(difference(ids(expand(kBase)), ids(expand(changed))).size() == 15U) << key;
  }
  json steady = kBase;
  steady["run"]["steady"] = {{"plateau_tolerance", 0.1}};
  EXPECT_EQ(difference(ids(expand(kBase)), ids(expand(steady))).size(), 15U);
}

TEST(JobIdentity, BookkeepingDoesNotChangeIds) {
  json changed = kBase;
  changed["name"] = "another-name";
  changed["description"] = "same physics, another campaign";
  changed["run"]["checkpoint_interval"] = 5000;
  changed["run"]["progress_interval_s"] = 10.0;
  changed["mpi_ranks"] = 2;
  changed["backend"] = {{"local", {{"max_attempts", 2}}}};
  EXPECT_EQ(ids(expand(kBase)), ids(expand(changed)));
}

TEST(JobIdentity, EquivalentSpellingsGiveTheSameIds) {
  // Explicit defaults, a grid instead of states, 1e3 instead of 1000, reordered mu_ext.
  json spelled = json::parse(R"({
    "name": "identity", "seed": 12345, "realizations": 3,
    "protocol": {"dt": 0.02, "ptemp": 1.0},
    "run": {"min_steps": 10000, "max_steps": 100000, "sample_interval": 100},
    "grid": [{"P": [1e-3], "N": [3e2], "mu_ext": [0.3, 0.1, 0.2]},
             {"P": [1e-2], "N": [1e3], "mu_ext": {"from": 0.15, "to": 0.25, "count": 2}}]
  })");
  EXPECT_EQ(ids(expand(kBase)), ids(expand(spelled)));
}

TEST(JobIdentity, CampaignSeedChangesEveryJob) {
  json changed = kBase;
  changed["seed"] = 12346;
  EXPECT_EQ(difference(ids(expand(kBase)), ids(expand(changed))).size(), 15U);
}

TEST(JobIdentity, IsotropicJobsFollowTheirStateAndLeaveShearIdsAlone) {
  json with = kBase;
  with["states"][0]["isotropic"] = true;  // the campaign's 3 realizations
  with["states"][1]["isotropic"] = 2;
  const auto c = expand(with);
  ASSERT_EQ(c.jobs.size(), 15U + 3U + 2U);
  EXPECT_EQ(c.states[0].isotropic, 3);
  EXPECT_EQ(c.states[1].isotropic, 2);
  std::set<std::string> shear, isotropic;
  std::set<std::uint32_t> iso_seeds;
  for (const auto& job : c.jobs) {
    if (job.spec.kind == rheo::JobKind::shear) {
      shear.insert(job.job_id);
      EXPECT_FALSE(rheo::job_identity(job.spec).contains("kind"));
      EXPECT_FALSE(rheo::job_identity(job.spec).at("run").contains("jamming"));
      continue;
    }
    isotropic.insert(job.job_id);
    iso_seeds.insert(job.spec.seed);
    EXPECT_EQ(job.spec.mu_ext, 0.0);
    EXPECT_EQ(rheo::job_identity(job.spec).at("kind"), "isotropic");
    EXPECT_EQ(rheo::job_id_from_identity(rheo::job_identity(job.spec)), job.job_id);
    EXPECT_EQ(job.spec.P, c.states[job.state_index].P);
    EXPECT_EQ(job.spec.N, c.states[job.state_index].N);
  }
  // Shear jobs keep the ids they have without isotropic jobs (and before kinds existed).
  EXPECT_EQ(shear, ids(expand(kBase)));
  EXPECT_EQ(isotropic.size(), 5U);
  EXPECT_EQ(iso_seeds.size(), 5U);
  // A state's isotropic jobs come after its shear jobs.
  EXPECT_EQ(c.jobs[8].spec.kind, rheo::JobKind::shear);
  EXPECT_EQ(c.jobs[9].spec.kind, rheo::JobKind::isotropic);
  EXPECT_EQ(c.jobs[11].state_index, 0U);
  EXPECT_EQ(c.jobs[12].spec.kind, rheo::JobKind::shear);
  EXPECT_EQ(c.jobs.back().state_index, 1U);
  // false asks for none; a grid takes the same key.
  json none = kBase;
  none["states"][0]["isotropic"] = false;
  EXPECT_EQ(ids(expand(none)), ids(expand(kBase)));
}

TEST(JobIdentity, IsotropicRunSettingsReachOnlyTheIsotropicJobs) {
  json with = kBase;
  with["states"][1]["isotropic"] = {{"realizations", 2}, {"run", {{"max_steps", 2e6}}}};
  const auto c = expand(with);
  ASSERT_EQ(c.jobs.size(), 17U);
  std::set<std::string> shear;
  int isotropic = 0;
  for (const auto& job : c.jobs) {
    if (job.spec.kind == rheo::JobKind::shear) {
      shear.insert(job.job_id);
      EXPECT_EQ(job.spec.run.max_steps, 100000);
    } else {
      ++isotropic;
      EXPECT_EQ(job.spec.run.max_steps, 2000000);
      EXPECT_EQ(job.spec.run.min_steps, 10000);  // the rest from the state's run
      EXPECT_EQ(rheo::job_identity(job.spec).at("run").at("max_steps"), 2000000);
    }
  }
  EXPECT_EQ(isotropic, 2);
  EXPECT_EQ(shear, ids(expand(kBase)));
  json default_count = kBase;
  default_count["states"][1]["isotropic"] = json::object();  // the campaign's realizations
  EXPECT_EQ(expand(default_count).jobs.size(), 18U);
}

TEST(JobIdentity, JammingCriteriaChangeOnlyIsotropicIds) {
  json base = kBase;
  base["states"][0]["isotropic"] = 1;
  json changed = base;
  changed["run"]["jamming"] = {{"ke_ratio", 1e-9}};
  const auto a = ids(expand(base)), b = ids(expand(changed));
  EXPECT_EQ(difference(a, b).size(), 1U);  // only the isotropic job
  // Its kind and its seed stream keep it apart from a shear job at mu_ext = 0.
  json zero = kBase;
  zero["states"][0]["mu_ext"] = {0.0};
  zero["states"][0]["isotropic"] = 1;
  const auto z = expand(zero);
  std::set<std::string> zero_ids = ids(z);
  EXPECT_EQ(zero_ids.size(), z.jobs.size());
}

TEST(JobSpecKind, ParsedCheckedAndWritten) {
  json doc = {{"schema", "rheosweep.job/1"},
              {"N", 100},
              {"P", 1e-3},
              {"mu_ext", 0},
              {"seed", 3},
              {"job_dir", "."},
              {"kind", "isotropic"}};
  const rheo::JobSpec spec = rheo::job_spec_from_json(doc);
  EXPECT_EQ(spec.kind, rheo::JobKind::isotropic);
  EXPECT_EQ(rheo::to_json(spec).at("kind"), "isotropic");
  EXPECT_EQ(rheo::job_spec_from_json(rheo::to_json(spec)).kind, rheo::JobKind::isotropic);
  json old = doc;
  old.erase("kind");  // a JOB.json from before kinds: shear
  EXPECT_EQ(rheo::job_spec_from_json(old).kind, rheo::JobKind::shear);
  json sheared = doc;
  sheared["mu_ext"] = 0.2;
  try {
    (void)rheo::job_spec_from_json(sheared);
    FAIL() << "an isotropic job with mu_ext 0.2 was accepted";
  } catch (const rheo::SpecError& e) {
    EXPECT_EQ(e.pointer(), "/mu_ext");
    EXPECT_NE(e.message().find("must be 0 for an isotropic job"), std::string::npos);
  }
  json bad = doc;
  bad["kind"] = "oscillatory";
  try {
    (void)rheo::job_spec_from_json(bad);
    FAIL() << "an unknown kind was accepted";
  } catch (const rheo::SpecError& e) {
    EXPECT_EQ(e.pointer(), "/kind");
  }
  json criteria = doc;
  criteria["run"] = {{"jamming", {{"ke_ratio", 1e-9}, {"hold_time", 50}}}};
  const auto parsed = rheo::job_spec_from_json(criteria);
  EXPECT_EQ(parsed.run.jamming.ke_ratio, 1e-9);
  EXPECT_EQ(parsed.run.jamming.hold_time, 50);
  EXPECT_EQ(parsed.run.jamming.rate, rheo::JammingCriteria{}.rate);
}

}  // namespace

TEST(JobIdentity, PointIdentityHashesExactlyAsTheCanonicalDocument) {
  const auto c = expand(kBase);
  rheo::JobSpec spec = c.jobs.front().spec;
  const rheo::PointIdentity fast(rheo::job_identity(spec));
  for (const double mu : {0.0, -0.0, 0.1, 0.1 + 0.2, 1e-300, 0.5, 123456.789, 5e-324}) {
    for (const std::uint32_t seed : {1U, 12345U, 2147483647U, 4294967295U}) {
      spec.mu_ext = mu;
      spec.seed = seed;
      EXPECT_EQ(fast.job_id(mu, seed), rheo::job_id_from_identity(rheo::job_identity(spec)))
          << "mu_ext " << mu << " seed " << seed;
    }
  }
}

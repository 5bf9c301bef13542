#include "campaign_expansion.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "campaign_diagnostics.hpp"

namespace rheo {
namespace {

using campaign_detail::number_text;

constexpr std::uint32_t kIsotropicSalt = 0x69736f00U;  // "iso\0": isotropic seeds' own stream

// The seed of realization REALIZATION at MU of STATE: derive_seed, salted until it differs from
// the seeds of the realizations before it at the same point.
std::uint32_t point_seed(const CampaignState& state, std::uint64_t campaign_seed, double mu,
                         int realization) {
  std::vector<std::uint32_t> point_seeds;
  std::uint32_t seed = 0;
  for (int r = 0; r <= realization; ++r) {
    std::uint32_t salt = 0;
    seed = derive_seed(campaign_seed, state.P, state.N, mu, r, salt);
    while (std::find(point_seeds.begin(), point_seeds.end(), seed) != point_seeds.end()) {
      seed = derive_seed(campaign_seed, state.P, state.N, mu, r, ++salt);
    }
    point_seeds.push_back(seed);
  }
  return seed;
}

PlannedJob point_job(const CampaignState& state, std::size_t state_index,
                     const PointIdentity& identity, double mu, int realization,
                     std::uint32_t seed) {
  PlannedJob job;
  job.state_index = state_index;
  job.realization = realization;
  job.spec.N = state.N;
  job.spec.P = state.P;
  job.spec.mu_ext = mu;
  job.spec.seed = seed;
  job.spec.mpi_ranks = state.mpi_ranks;
  job.spec.protocol = state.protocol;
  job.spec.run = state.run;
  job.job_id = identity.job_id(mu, seed);
  job.spec.job_id = job.job_id;
  job.cost = job_cost(job.spec);
  return job;
}

PointIdentity state_identity_of(const CampaignState& state) {
  JobSpec state_spec;
  state_spec.N = state.N;
  state_spec.P = state.P;
  state_spec.protocol = state.protocol;
  state_spec.run = state.run;
  return PointIdentity(job_identity(state_spec));
}

}  // namespace

namespace campaign_detail {

std::vector<PlannedJob> expand_jobs(const std::vector<CampaignState>& states,
                                    std::uint64_t campaign_seed, int realizations,
                                    std::vector<CampaignIssue>& issues) {
  std::vector<PlannedJob> jobs;
  std::size_t total = 0;
  for (const auto& state : states)
    total += state.mu_ext.size() * static_cast<std::size_t>(realizations) +
             static_cast<std::size_t>(state.isotropic);
  jobs.reserve(total);
  std::unordered_map<std::string, std::size_t> by_id;
  by_id.reserve(total);
  for (std::size_t s = 0; s < states.size(); ++s) {
    const CampaignState& state = states[s];
    // Every job of a state shares protocol and run; only N, P, mu_ext and seed differ
    // (job_identity of each spec gives the same document, which the tests check).
    const PointIdentity state_identity = state_identity_of(state);
    for (double mu : state.mu_ext) {
      std::vector<std::uint32_t> point_seeds;
      for (int r = 0; r < realizations; ++r) {
        std::uint32_t salt = 0;
        std::uint32_t seed = derive_seed(campaign_seed, state.P, state.N, mu, r, salt);
        while (std::find(point_seeds.begin(), point_seeds.end(), seed) != point_seeds.end()) {
          seed = derive_seed(campaign_seed, state.P, state.N, mu, r, ++salt);
        }
        point_seeds.push_back(seed);
        PlannedJob job = point_job(state, s, state_identity, mu, r, seed);
        if (auto [it, inserted] = by_id.emplace(job.job_id, jobs.size()); !inserted) {
          issues.push_back({state.where, "job identity " + job.job_id + " of mu_ext=" +
                                             number_text(mu) + " collides with job " +
                                             std::to_string(it->second) + "; change the seed"});
        }
        jobs.push_back(std::move(job));
      }
    }
    // The state's jamming reference: isotropic jobs at its (P, N), seeded apart from the shear
    // jobs (a salt of their own), with "kind" in their identity.
    std::vector<std::uint32_t> iso_seeds;
    for (int r = 0; r < state.isotropic; ++r) {
      std::uint32_t salt = kIsotropicSalt;
      std::uint32_t seed = derive_seed(campaign_seed, state.P, state.N, 0.0, r, salt);
      while (std::find(iso_seeds.begin(), iso_seeds.end(), seed) != iso_seeds.end()) {
        seed = derive_seed(campaign_seed, state.P, state.N, 0.0, r, ++salt);
      }
      iso_seeds.push_back(seed);
      PlannedJob job;
      job.state_index = s;
      job.realization = r;
      job.spec.N = state.N;
      job.spec.P = state.P;
      job.spec.protocol = state.protocol;
      job.spec.run = state.isotropic_run;
      job.spec.kind = JobKind::isotropic;
      job.spec.mu_ext = 0.0;
      job.spec.seed = seed;
      job.spec.mpi_ranks = state.mpi_ranks;
      job.job_id = job_id_from_identity(job_identity(job.spec));
      job.spec.job_id = job.job_id;
      job.cost = job_cost(job.spec);
      if (auto [it, inserted] = by_id.emplace(job.job_id, jobs.size()); !inserted) {
        issues.push_back({state.where, "job identity " + job.job_id +
                                           " of an isotropic job collides with job " +
                                           std::to_string(it->second) + "; change the seed"});
      }
      jobs.push_back(std::move(job));
    }
  }
  return jobs;
}

}  // namespace campaign_detail

bool has_placement(const Campaign& campaign) {
  return std::any_of(campaign.states.begin(), campaign.states.end(), [](const CampaignState& s) {
    return !s.I_target.empty() || s.arrest_boundary.has_value();
  });
}

PlannedJob planned_job(const Campaign& campaign, std::size_t state_index, double mu_ext,
                       int realization) {
  const CampaignState& state = campaign.states.at(state_index);
  if (realization < 0 || !(mu_ext >= 0)) {
    throw std::invalid_argument("planned_job: realization and mu_ext must be >= 0");
  }
  const double mu = mu_ext == 0.0 ? 0.0 : mu_ext;
  return point_job(state, state_index, state_identity_of(state), mu, realization,
                   point_seed(state, campaign.seed, mu, realization));
}

}  // namespace rheo

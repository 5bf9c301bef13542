#pragma once
// A campaign's states expanded into its jobs: seeds, identities and costs (not installed).
#include <cstdint>
#include <vector>

#include "rheo/campaign.hpp"

namespace rheo::campaign_detail {

/// Every job of STATES, in state / mu_ext / realization order, each state's isotropic jobs
/// after its shear jobs (Campaign::jobs). Realizations of one point whose derived seeds collide
/// are salted apart; two jobs with one identity add an issue at their state to ISSUES.
std::vector<PlannedJob> expand_jobs(const std::vector<CampaignState>& states,
                                    std::uint64_t campaign_seed, int realizations,
                                    std::vector<CampaignIssue>& issues);

}  // namespace rheo::campaign_detail

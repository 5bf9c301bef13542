#pragma once
// Campaigns: a JSON file (schemas/campaign.schema.json) expanded into jobs.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rheo/job_spec.hpp"

namespace rheo {

/// One problem in a campaign file: where (JSON pointer, or line:column for syntax errors)
/// and what (expected vs found).
struct CampaignIssue {
  std::string where;
  std::string message;
};

/// Thrown by load_campaign; what() lists every issue as "FILE: WHERE: MESSAGE" lines.
class CampaignError : public std::runtime_error {
 public:
  CampaignError(std::string file, std::vector<CampaignIssue> issues);
  const std::string& file() const { return file_; }
  const std::vector<CampaignIssue>& issues() const { return issues_; }

 private:
  std::string file_;
  std::vector<CampaignIssue> issues_;
};

/// One simulation of a campaign. `spec` is complete except for job_dir (set by the runner).
struct PlannedJob {
  std::string job_id;          ///< identity: hash of everything that changes the physics
  std::size_t state_index = 0; ///< index into Campaign::states
  int realization = 0;         ///< 0 .. realizations-1
  JobSpec spec;                ///< N, P, mu_ext, seed, protocol, run
  double cost = 0;             ///< expected cost (arbitrary units ~ particle-steps) for ordering
  nlohmann::json identity;     ///< the canonical document that was hashed into job_id
};

struct CampaignState {
  double P = 0;
  std::int64_t N = 0;
  std::vector<double> mu_ext;
};

struct Campaign {
  std::string name;
  std::filesystem::path file;
  std::uint64_t seed = 0;
  int realizations = 1;
  nlohmann::json document;     ///< the campaign as read (after validation)
  nlohmann::json backend;      ///< backend settings ({} when absent), see docs/slurm.md
  std::vector<CampaignState> states;
  std::vector<PlannedJob> jobs;  ///< every simulation, in state / mu_ext / realization order
};

/// Reads, validates (schema + semantics) and expands FILE. Throws CampaignError listing every
/// issue found; never returns a partially valid campaign.
Campaign load_campaign(const std::filesystem::path& file);

/// Same from an in-memory document; SOURCE names it in errors.
Campaign campaign_from_json(const nlohmann::json& doc, const std::string& source);

}  // namespace rheo

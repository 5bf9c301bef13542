// A campaign document turned into a Campaign: the schema's issues, then the states and their
// settings (campaign_states.cpp), then the jobs (campaign_expansion.cpp). Reading the file and
// its text is campaign_reading.cpp's.
#include "rheo/campaign.hpp"

#include <utility>

#include "campaign_detail.hpp"
#include "campaign_diagnostics.hpp"
#include "campaign_expansion.hpp"
#include "campaign_states.hpp"

namespace rheo {

namespace campaign_detail {

Campaign campaign_from_document(const nlohmann::json& doc, const std::string& source,
                                std::vector<CampaignIssue> issues, Expansion expansion) {
  for (auto& issue : schema_issues(doc)) issues.push_back(std::move(issue));
  if (!doc.is_object()) throw CampaignError(source, std::move(issues));
  CampaignStates read = read_states(doc, issues);
  if (!issues.empty()) throw CampaignError(source, sorted_unique_issues(std::move(issues)));
  Campaign campaign;
  campaign.name = doc.at("name").get<std::string>();
  campaign.file = source;
  campaign.seed = doc.at("seed").get<std::uint64_t>();
  campaign.realizations = doc.value("realizations", 1);
  campaign.document = doc;
  campaign.backend = doc.value("backend", nlohmann::json::object());
  campaign.settings = std::move(read.settings);
  campaign.states = std::move(read.states);
  if (expansion == Expansion::states_only) return campaign;
  campaign.jobs = expand_jobs(campaign.states, campaign.seed, campaign.realizations, issues);
  if (!issues.empty()) throw CampaignError(source, std::move(issues));
  return campaign;
}

}  // namespace campaign_detail

Campaign campaign_from_json(const nlohmann::json& doc, const std::string& source) {
  return campaign_detail::campaign_from_document(doc, source, {}, campaign_detail::Expansion::jobs);
}

Campaign campaign_states_from_json(const nlohmann::json& doc, const std::string& source) {
  return campaign_detail::campaign_from_document(doc, source, {},
                                                 campaign_detail::Expansion::states_only);
}

}  // namespace rheo

#pragma once
// Inside the Store: the current time in SQL, and inserting a campaign's jobs (shared by
// Store::sync_campaign and Store::add_placement_jobs, so both write the same columns).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "rheo/campaign.hpp"
#include "sqlite.hpp"

namespace rheo::store_detail {

/// The current UTC time as SQLite writes it (ISO-8601 with milliseconds).
inline constexpr std::string_view kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// SQL with every "$NOW" replaced by kNow.
std::string with_now(std::string_view sql);

/// Statements prepared once (per transaction): add() inserts a planned job as pending unless it
/// exists and links it to the campaign under its state index, in_campaign = 1.
class CampaignJobInserter {
 public:
  CampaignJobInserter(sqlite3* db, std::int64_t campaign_id, std::filesystem::path jobs_root);
  void add(const PlannedJob& planned);

 private:
  sql::Statement insert_job_, link_;
  std::int64_t campaign_id_;
  std::filesystem::path jobs_root_;
};

}  // namespace rheo::store_detail

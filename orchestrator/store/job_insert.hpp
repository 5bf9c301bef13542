#pragma once
// Inside the Store: the current time in SQL, and inserting a campaign's jobs (shared by
// Store::sync_campaign and Store::add_placement_jobs, so both write the same columns).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>

#include "rheo/campaign.hpp"
#include "rheo/util/json_splice.hpp"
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
  /// The stored spec document (to_json of the spec without job_dir). Within one campaign the
  /// jobs of one state and kind differ only in job_id, mu_ext and seed (expand_jobs and
  /// planned_job give each the state's N, P, mpi_ranks, protocol and run): one dump per state
  /// and kind, open at those three.
  std::string spec_document(const PlannedJob& planned);

  sql::Statement insert_job_, link_;
  std::int64_t campaign_id_;
  std::filesystem::path jobs_root_;
  std::map<std::pair<std::size_t, int>, util::JsonSplice> documents_;  ///< by (state, kind)
};

}  // namespace rheo::store_detail

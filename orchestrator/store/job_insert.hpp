#pragma once
// Inside the Store: the current time in SQL, and inserting a campaign's jobs (shared by
// Store::sync_campaign and Store::add_placement_jobs, so both write the same columns).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include "rheo/campaign.hpp"
#include "rheo/util/json_splice.hpp"
#include "sqlite.hpp"

namespace rheo::store_detail {

/// The current UTC time as SQLite writes it (ISO-8601 with milliseconds).
inline constexpr std::string_view kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// SQL with every "$NOW" replaced by kNow.
std::string with_now(std::string_view sql);

/// A trigger dropped for the rest of a transaction and re-created from its own SQL text
/// (sqlite_master.sql) by restore(). Only inside a transaction: if restore() is not reached, the
/// rollback brings the trigger back with everything else. Throws StoreError if there is no
/// trigger NAME.
class SuspendedTrigger {
 public:
  SuspendedTrigger(sqlite3* db, std::string name);
  void restore();

 private:
  sqlite3* db_;
  std::string name_, sql_;
};

/// How the links that CampaignJobInserter::add() makes are counted in job_counts.
enum class LinkCounting {
  by_trigger,  ///< the job_counts_link trigger counts each link as it is inserted
  /// The caller has suspended job_counts_link (SuspendedTrigger) for a campaign that has no
  /// links yet: add() counts in memory and write_link_counts() adds one row per point and
  /// status. 10^5 links: 0.09 s instead of 0.53 s (docs/benchmarks.md, "Scale").
  in_memory,
};

/// Statements prepared once (per transaction): add() inserts a planned job as pending unless it
/// exists and links it to the campaign under its state index, in_campaign = 1.
class CampaignJobInserter {
 public:
  CampaignJobInserter(sqlite3* db, std::int64_t campaign_id, std::filesystem::path jobs_root,
                      LinkCounting counting = LinkCounting::by_trigger);
  void add(const PlannedJob& planned);
  /// With LinkCounting::in_memory: adds the counted links to job_counts (what the trigger would
  /// have added, row for row). Call once, after the last add().
  void write_link_counts();

 private:
  /// The stored spec document (to_json of the spec without job_dir), open at job_id, mu_ext
  /// and seed, and its run's step range. Within one campaign the jobs of one state and kind
  /// differ only in those three (expand_jobs and planned_job give each the state's N, P,
  /// mpi_ranks, protocol and run): one dump per state and kind.
  struct StateDocument {
    util::JsonSplice splice;
    std::int64_t min_steps, max_steps;
  };
  const StateDocument& state_document(const PlannedJob& planned);

  /// A job_counts row's key without the campaign and in_campaign (always 1 here).
  struct CountKey {
    std::int64_t state_index;
    double P;
    std::int64_t N;
    double mu_ext;
    std::int64_t min_steps, max_steps;
    std::string status;
    bool operator<(const CountKey& other) const {
      return std::tie(state_index, P, N, mu_ext, min_steps, max_steps, status) <
             std::tie(other.state_index, other.P, other.N, other.mu_ext, other.min_steps,
                      other.max_steps, other.status);
    }
  };
  /// The key of a job that was in the database before this add(): read from its row, as the
  /// trigger reads it.
  CountKey existing_job_key(const std::string& job_id, std::size_t state_index);

  sqlite3* db_;
  sql::Statement insert_job_, link_;
  std::int64_t campaign_id_;
  std::filesystem::path jobs_root_;
  LinkCounting counting_;
  std::map<std::pair<std::size_t, int>, StateDocument> documents_;  ///< by (state, kind)
  std::map<CountKey, std::int64_t> link_counts_;                    ///< in_memory counting
};

}  // namespace rheo::store_detail

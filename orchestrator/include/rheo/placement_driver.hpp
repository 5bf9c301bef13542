#pragma once
// Drives placement (rheo/placement.hpp) for one campaign against its Store: after every
// result `run` calls top_up(), which re-links the jobs placement made earlier (a sync of the
// campaign unlinks them), asks place_state for every state with I_target or arrest_boundary,
// creates the jobs it wants, records how each target stands (the `targets` view), and returns
// the jobs that are new to this run. Everything it decides follows from the database, so an
// orchestrator killed in the middle of a placement continues it on the next `run`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "rheo/campaign.hpp"
#include "rheo/placement.hpp"
#include "rheo/store.hpp"

namespace rheo {

class PlacementDriver {
 public:
  PlacementDriver(const Campaign& campaign, Store& store, std::int64_t campaign_id,
                  std::filesystem::path jobs_root);

  /// Places what can be placed now; returns the ids of jobs it created or re-linked.
  std::vector<std::string> top_up();

  /// The outcomes of the last top_up, per state index.
  const std::map<std::size_t, StatePlacement>& last() const { return last_; }

 private:
  const Campaign& campaign_;
  Store& store_;
  std::int64_t campaign_id_;
  std::filesystem::path jobs_root_;
  std::map<std::size_t, StatePlacement> last_;
  std::map<std::string, std::string> said_;  ///< last status line logged per target
};

}  // namespace rheo

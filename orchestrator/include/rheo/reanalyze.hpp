#pragma once
// Recomputes the statistics and classification of recorded results from their stored series
// with the current analysis (rheo/run_analysis.hpp), without rerunning any simulation.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rheo/store.hpp"

namespace rheo {

struct ReanalysisSummary {
  int results = 0;                       ///< results reanalyzed
  int status_changed = 0;                ///< of which the classification changed
  std::map<std::string, int> by_status;  ///< new classification counts
  std::vector<std::string> changes;      ///< "job_id: done -> not_steady (reason)" lines
};

/// Reanalyzes every result of STORE (of CAMPAIGN's jobs when given; only those older than
/// kAnalysisVersion when ONLY_STALE), each in its own transaction. Throws StoreError when a
/// job's stored spec, result or series cannot be read (results already done stay done), and
/// when CAMPAIGN is given but unknown.
ReanalysisSummary reanalyze(Store& store, const std::optional<std::string>& campaign,
                            bool only_stale);

}  // namespace rheo

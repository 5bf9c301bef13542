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
  /// "job_id: why" for each job whose data could not be reanalyzed (a cell length of 0 in its
  /// series, a damaged spec): it keeps its stored result.
  std::vector<std::string> not_reanalyzed;
};

/// Reanalyzes every result of STORE (of CAMPAIGN's jobs when given; only those older than
/// kAnalysisVersion when ONLY_STALE), each in its own transaction. A job whose data cannot be
/// reanalyzed is listed in not_reanalyzed and keeps its stored result; the others go on.
/// Throws StoreError when the database fails (results already done stay done) and when
/// CAMPAIGN is given but unknown.
ReanalysisSummary reanalyze(Store& store, const std::optional<std::string>& campaign,
                            bool only_stale);

}  // namespace rheo

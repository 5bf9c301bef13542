// `rheosweep status`: the Store's summary (status_view), then per campaign its placement and
// remaining cost (placement_view).
#include <iostream>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "placement_view.hpp"
#include "status_view.hpp"

namespace rheo::cli {

int cmd_status(const std::filesystem::path& db, bool as_json) {
  const auto store = open_existing(db);
  const StatusSummary summary = store->status();
  if (as_json) {
    nlohmann::json doc = status_to_json(summary);
    for (std::size_t k = 0; k < summary.campaigns.size() && k < doc["campaigns"].size(); ++k) {
      const auto extra = placement_and_cost(*store, summary.campaigns[k].campaign_id);
      if (!extra) continue;
      doc["campaigns"][k]["targets"] = targets_to_json(extra->targets);
      doc["campaigns"][k]["remaining"] = to_json(extra->remaining);
    }
    std::cout << doc.dump(2) << '\n';
  } else {
    print_status(summary, db.string(), std::cout);
    // Placement and the cost model, per campaign (docs/placement.md).
    for (const auto& c : summary.campaigns) {
      const auto extra = placement_and_cost(*store, c.campaign_id);
      if (!extra) continue;
      if (summary.campaigns.size() > 1) std::cout << "campaign \"" << c.name << "\":\n";
      print_placement_and_cost(*extra, std::cout);
    }
  }
  return kExitSuccess;
}

}  // namespace rheo::cli

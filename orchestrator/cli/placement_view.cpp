#include "placement_view.hpp"

#include <exception>
#include <string>

#include "rheo/campaign.hpp"
#include "rheo/placement_role.hpp"
#include "table.hpp"

namespace rheo::cli {

std::optional<PlacementAndCost> placement_and_cost(const Store& store, std::int64_t campaign_id) {
  const auto source = store.campaign_source(campaign_id);
  if (!source) return std::nullopt;
  std::optional<Campaign> campaign;
  try {
    campaign = campaign_states_from_json(nlohmann::json::parse(source->first), source->second);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  PlacementAndCost out;
  out.targets = store.placements(campaign_id);
  out.remaining =
      remaining_cost(*campaign, &store, campaign_id, runnable_in_store(store, campaign_id));
  return out;
}

nlohmann::json targets_to_json(const std::vector<PlacementRecord>& targets) {
  using nlohmann::json;
  json out = json::array();
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  for (const auto& p : targets) {
    out.push_back({{"P", p.P},
                   {"N", p.N},
                   {"kind", p.kind},
                   {"target", p.target},
                   {"I_convention", p.I_convention},
                   {"tolerance", p.tolerance},
                   {"status", to_string(p.status)},
                   {"mu_ext", opt(p.mu_ext)},
                   {"I", opt(p.I)},
                   {"I_err", opt(p.I_err)},
                   {"lo", opt(p.lo)},
                   {"hi", opt(p.hi)},
                   {"probes", p.probes},
                   {"reason", p.reason}});
  }
  return out;
}

void print_placement_and_cost(const PlacementAndCost& progress, std::ostream& out) {
  if (!progress.targets.empty()) {
    Table table({"P", "N", "target", "status", "mu_ext", "I", "probes", "reason"});
    auto num = [](const std::optional<double>& v) { return v ? format_g(*v) : std::string("-"); };
    for (const auto& p : progress.targets) {
      const bool boundary = p.kind == kArrestBoundaryKind;
      std::string mu = num(p.mu_ext);
      if (boundary && p.lo && p.hi) mu += " [" + num(p.lo) + ", " + num(p.hi) + "]";
      std::string I = num(p.I);
      if (p.I_err) I += " +- " + num(p.I_err);
      table.add({format_g(p.P), std::to_string(p.N),
                 boundary ? std::string("arrest")
                          : (p.I_convention == "paper" ? "I_paper=" : "I=") + format_g(p.target),
                 to_string(p.status), mu, I, std::to_string(p.probes), p.reason});
    }
    out << "targets:\n";
    table.print(out);
  }
  print_remaining_cost(progress.remaining, out);
}

}  // namespace rheo::cli

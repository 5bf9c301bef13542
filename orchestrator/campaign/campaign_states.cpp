#include "campaign_states.hpp"

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include "campaign_detail.hpp"
#include "campaign_diagnostics.hpp"
#include "campaign_layers.hpp"
#include "campaign_mu_ext.hpp"

namespace rheo::campaign_detail {
namespace {

using nlohmann::json;

// A (P, N) state as written, before its parameters are layered.
struct Candidate {
  std::string where;    ///< the state or grid that defines it
  std::string N_where;  ///< pointer of its N value
  double P = 0;
  std::int64_t N = 0;
  const json* mu_ext = nullptr;  ///< null when the state gives none
  std::string mu_where;
  const json* object = nullptr;     ///< the state or grid object itself
  std::optional<Layer> own;         ///< the grid's or state's own settings
  const json* isotropic = nullptr;  ///< its "isotropic" (jamming reference) request, if any
};

// Isotropic (jamming) jobs asked for by a state's or grid's "isotropic": true means the
// campaign's realizations, a number that many, false or absent none; an object says
// {"realizations"?: n, "run"?: {...}} (run settings for those jobs only).
int isotropic_count(const json* request, int realizations) {
  if (request == nullptr) return 0;
  if (request->is_boolean()) return request->get<bool>() ? realizations : 0;
  if (request->is_object()) return request->value("realizations", realizations);
  return request->get<int>();
}

// Simulations DOC asks for, counted from the sizes of its lists (no expansion; parts with the
// wrong shape count 0, the schema reports them).
double counted_jobs(const json& doc) {
  auto mu_count = [](const json& state) -> double {
    const auto mu = state.find("mu_ext");
    if (mu == state.end()) return 0;
    if (mu->is_array()) return static_cast<double>(mu->size());
    if (mu->is_object() && mu->contains("count") && (*mu)["count"].is_number()) {
      return std::max(0.0, (*mu)["count"].get<double>());
    }
    return 0;
  };
  auto size_of = [](const json& object, const char* key) -> double {
    const auto it = object.find(key);
    if (it == object.end()) return 0;
    return it->is_array() ? static_cast<double>(it->size()) : 1.0;
  };
  double jobs = 0;
  if (auto it = doc.find("states"); it != doc.end() && it->is_array()) {
    for (const auto& state : *it) {
      if (state.is_object()) jobs += mu_count(state);
    }
  }
  if (auto it = doc.find("grid"); it != doc.end()) {
    auto add_grid = [&](const json& grid) {
      if (grid.is_object()) jobs += size_of(grid, "P") * size_of(grid, "N") * mu_count(grid);
    };
    if (it->is_array()) {
      for (const auto& grid : *it) add_grid(grid);
    } else {
      add_grid(*it);
    }
  }
  const auto r = doc.find("realizations");
  return jobs * (r != doc.end() && r->is_number() ? std::max(1.0, r->get<double>()) : 1.0);
}

class StatesReader {
 public:
  StatesReader(const json& doc, std::vector<CampaignIssue>& issues) : doc_(doc), issues_(issues) {
    earlier_issue_pointers_.reserve(issues.size());
    for (const auto& issue : issues) earlier_issue_pointers_.push_back(issue.where);
  }

  CampaignStates read() {
    CampaignStates out;
    if (!doc_.contains("states") && !doc_.contains("grid")) {
      add("/states", "missing: a campaign needs \"states\" or \"grid\" (or both)");
      return out;
    }
    const bool config_clean =
        clean("/run") && clean("/protocol") && clean("/overrides") && clean("/mpi_ranks");
    // Counted before anything is expanded: a grid of 10^8 jobs must not be built to be refused.
    if (const double jobs = counted_jobs(doc_); jobs > static_cast<double>(kMaxCampaignJobs)) {
      add("", "expands to " + number_text(jobs) +
                  " simulations (states x mu_ext values x realizations); at most " +
                  std::to_string(kMaxCampaignJobs) +
                  " per campaign: split it into several campaigns");
      return out;
    }
    if (clean("/overrides")) rules_ = override_rules(doc_);
    const auto candidates = read_candidates();
    read_backend_settings();
    std::map<std::pair<double, std::int64_t>, std::string> seen;
    for (const auto& candidate : candidates) {
      const auto key = std::make_pair(candidate.P, candidate.N);
      if (auto it = seen.find(key); it != seen.end()) {
        add(candidate.where, "duplicate state P=" + number_text(candidate.P) +
                                 ", N=" + std::to_string(candidate.N) + " (first at " + it->second +
                                 "); expected each (P, N) once");
        continue;
      }
      seen.emplace(key, candidate.where);
      if (!config_clean) continue;
      if (auto state = layered_state(candidate)) out.states.push_back(std::move(*state));
    }
    for (const auto& rule : rules_) {
      if (!rule.used && config_clean && all_candidates_read_) {
        add(rule.layer.where + "/where",
            "matches no state of the campaign, found " +
                describe_value(doc_.at(json::json_pointer(rule.layer.where + "/where"))));
      }
    }
    out.settings = settings_;
    return out;
  }

 private:
  void add(std::string where, std::string message) {
    issues_.push_back({std::move(where), std::move(message)});
  }

  // True when no earlier issue is at or below POINTER.
  bool clean(const std::string& pointer) const {
    return std::none_of(earlier_issue_pointers_.begin(), earlier_issue_pointers_.end(),
                        [&](const std::string& where) {
                          return where.empty() || where == pointer ||
                                 where.rfind(pointer + "/", 0) == 0;
                        });
  }

  std::vector<Candidate> read_candidates() {
    std::vector<Candidate> out;
    for (const char* key : {"states", "grid"}) {
      if (doc_.contains(key) && !clean(std::string("/") + key)) all_candidates_read_ = false;
    }
    if (auto it = doc_.find("states"); it != doc_.end() && it->is_array()) {
      for (std::size_t i = 0; i < it->size(); ++i) {
        const std::string where = "/states/" + std::to_string(i);
        if (!clean(where)) {
          all_candidates_read_ = false;
          continue;
        }
        const json& state = (*it)[i];
        Candidate c;
        c.where = where;
        c.N_where = where + "/N";
        c.P = state.at("P").get<double>();
        c.N = static_cast<std::int64_t>(state.at("N").get<double>());
        c.mu_ext = state.contains("mu_ext") ? &state.at("mu_ext") : nullptr;
        c.mu_where = where + "/mu_ext";
        c.object = &state;
        c.own = layer_of(state, where);
        if (auto iso = state.find("isotropic"); iso != state.end()) c.isotropic = &*iso;
        out.push_back(std::move(c));
      }
    }
    if (auto it = doc_.find("grid"); it != doc_.end()) {
      std::vector<std::pair<const json*, std::string>> grids;
      if (it->is_object()) grids.emplace_back(&*it, "/grid");
      if (it->is_array()) {
        for (std::size_t i = 0; i < it->size(); ++i) {
          grids.emplace_back(&(*it)[i], "/grid/" + std::to_string(i));
        }
      }
      for (const auto& [grid, where] : grids) {
        if (!clean(where)) {
          all_candidates_read_ = false;
          continue;
        }
        const json& pressures = grid->at("P");
        const json& sizes = grid->at("N");
        for (const json& pressure : pressures) {
          for (std::size_t n = 0; n < sizes.size(); ++n) {
            Candidate c;
            c.where = where;
            c.N_where = where + "/N/" + std::to_string(n);
            c.P = pressure.get<double>();
            c.N = static_cast<std::int64_t>(sizes[n].get<double>());
            c.mu_ext = grid->contains("mu_ext") ? &grid->at("mu_ext") : nullptr;
            c.mu_where = where + "/mu_ext";
            c.object = grid;
            c.own = layer_of(*grid, where);
            if (auto iso = grid->find("isotropic"); iso != grid->end()) c.isotropic = &*iso;
            out.push_back(std::move(c));
          }
        }
      }
    }
    return out;
  }

  // The backend object: its values and the rules between them are backend_settings.cpp's.
  void read_backend_settings() {
    if (!clean("/backend")) return;
    std::vector<SettingIssue> found;
    settings_ = rheo::read_backend_settings(doc_.value("backend", json()), found);
    for (auto& issue : found) add(std::move(issue.where), std::move(issue.message));
  }

  std::optional<CampaignState> layered_state(const Candidate& c) {
    std::vector<Layer> layers;
    layers.push_back(layer_of(doc_, ""));
    for (auto& rule : rules_) {
      if (rule.matches(c.P, c.N)) {
        rule.used = true;
        layers.push_back(rule.layer);
      }
    }
    if (c.own) layers.push_back(*c.own);
    const LayeredSettings layered = layered_settings(layers);

    const std::size_t before = issues_.size();
    auto check_order = [&](const json& values, const char* low_key, const char* high_key) {
      if (auto issue = order_issue(layered, values, c.where, low_key, high_key)) {
        issues_.push_back(std::move(*issue));
      }
    };
    check_order(layered.protocol, "protocol/d_min", "protocol/d_max");
    check_order(layered.run, "run/min_steps", "run/max_steps");
    check_order(layered.run, "run/sample_interval", "run/max_steps");
    if (auto issue = size_class_issue(settings_.slurm, c.N)) add(c.N_where, *issue);
    std::vector<double> mu_ext;
    if (c.mu_ext != nullptr) mu_ext = mu_ext_values(*c.mu_ext, c.mu_where, issues_);
    const json& object = *c.object;
    if (c.mu_ext == nullptr && !object.contains("I_target") &&
        !object.contains("arrest_boundary") && c.isotropic == nullptr) {
      add(c.where,
          "missing: a state needs \"mu_ext\", \"I_target\", \"arrest_boundary\" or "
          "\"isotropic\"");
    }
    for (const char* key : {"I_tolerance", "I_convention", "max_probes"}) {
      if (object.contains(key) && !object.contains("I_target")) {
        add(c.where + "/" + key, std::string("applies only with \"I_target\", which this state "
                                             "does not give"));
      }
    }
    if (issues_.size() != before) return std::nullopt;

    CampaignState state;
    state.P = c.P;
    state.N = c.N;
    state.mu_ext = std::move(mu_ext);
    if (auto it = object.find("I_target"); it != object.end()) {
      state.I_target = it->get<std::vector<double>>();
      std::sort(state.I_target.begin(), state.I_target.end());
    }
    state.I_tolerance = object.value("I_tolerance", kDefaultITolerance);
    state.I_target_paper = object.value("I_convention", std::string("paper")) == "paper";
    state.max_probes = object.value("max_probes", kDefaultMaxProbes);
    if (auto it = object.find("arrest_boundary"); it != object.end()) {
      ArrestBoundarySearch search;
      search.tolerance = it->value("tolerance", search.tolerance);
      search.realizations = it->value("realizations", search.realizations);
      search.max_probes = it->value("max_probes", search.max_probes);
      state.arrest_boundary = search;
    }
    state.where = c.where;
    state.mpi_ranks = layered.mpi_ranks;
    const auto r = doc_.find("realizations");
    state.isotropic =
        isotropic_count(c.isotropic, r != doc_.end() && r->is_number_integer() ? r->get<int>() : 1);
    try {
      state.protocol = protocol_from_json(layered.protocol, c.where + "/protocol");
      state.run = run_from_json(layered.run, c.where + "/run");
      state.isotropic_run = state.run;
      if (c.isotropic != nullptr && c.isotropic->is_object() && c.isotropic->contains("run")) {
        json iso_run = layered.run;
        iso_run.merge_patch(c.isotropic->at("run"));
        make_step_counts_integral(iso_run);
        state.isotropic_run = run_from_json(iso_run, c.where + "/isotropic/run");
      }
    } catch (const SpecError& e) {
      add(e.pointer(), e.message());
      return std::nullopt;
    }
    return state;
  }

  const json& doc_;
  std::vector<CampaignIssue>& issues_;
  std::vector<std::string> earlier_issue_pointers_;
  std::vector<OverrideRule> rules_;
  BackendSettings settings_;
  bool all_candidates_read_ = true;  ///< no state or grid was skipped for earlier issues
};

}  // namespace

CampaignStates read_states(const json& doc, std::vector<CampaignIssue>& issues) {
  return StatesReader(doc, issues).read();
}

}  // namespace rheo::campaign_detail

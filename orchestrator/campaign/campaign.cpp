#include "rheo/campaign.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_map>

#include "campaign_detail.hpp"
#include "rheo/json_limits.hpp"
#include "rheo/json_schema.hpp"

namespace rheo {
namespace {

using campaign_detail::describe_value;
using nlohmann::json;

std::string format_issues(const std::string& file, const std::vector<CampaignIssue>& issues) {
  std::string out;
  for (const auto& issue : issues) {
    if (!out.empty()) out += '\n';
    out += file + ": ";
    if (!issue.where.empty()) out += issue.where + ": ";
    out += issue.message;
  }
  return out;
}

// "12:7" for the character at zero-based OFFSET of TEXT (lines and columns count from 1).
std::string line_and_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return std::to_string(line) + ":" + std::to_string(offset - line_start + 1);
}

std::string syntax_message(const json::parse_error& error) {
  std::string what = error.what();
  if (auto pos = what.find("syntax error"); pos != std::string::npos) return what.substr(pos);
  if (auto pos = what.find("] "); pos != std::string::npos) return what.substr(pos + 2);
  return what;
}

// Compares JSON pointers token by token, array indices numerically, so issues read top-down.
bool pointer_less(const std::string& a, const std::string& b) {
  auto tokens = [](const std::string& pointer) {
    std::vector<std::string> out;
    std::size_t start = 1;
    while (start <= pointer.size() && !pointer.empty()) {
      const auto end = pointer.find('/', start);
      out.push_back(pointer.substr(start, end == std::string::npos ? end : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return out;
  };
  const auto ta = tokens(a);
  const auto tb = tokens(b);
  auto numeric = [](const std::string& t) {
    return !t.empty() && t.size() < 10 &&
           std::all_of(t.begin(), t.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  };
  for (std::size_t i = 0; i < std::min(ta.size(), tb.size()); ++i) {
    if (ta[i] == tb[i]) continue;
    if (numeric(ta[i]) && numeric(tb[i])) return std::stol(ta[i]) < std::stol(tb[i]);
    return ta[i] < tb[i];
  }
  return ta.size() < tb.size();
}

// Whole numbers print without a fraction ("3000", not "3000.0"), others round-trip.
std::string number_text(double value) {
  if (std::abs(value) < 1e15 && value == std::floor(value)) {
    return std::to_string(static_cast<std::int64_t>(value));
  }
  return json(value).dump();
}

double round_significant(double value, int digits) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*g", digits, value);
  return std::strtod(text, nullptr);
}

constexpr int kRangeDigits = 6;
constexpr std::uint32_t kIsotropicSalt = 0x69736f00U;  // "iso\0": isotropic seeds' own stream

// One level of parameter settings: the campaign itself, an override rule, a grid or a state.
struct Layer {
  std::string where;
  const json* protocol = nullptr;
  const json* run = nullptr;
  std::optional<int> mpi_ranks;
};

Layer layer_of(const json& object, std::string where) {
  Layer layer;
  layer.where = std::move(where);
  if (auto it = object.find("protocol"); it != object.end() && it->is_object()) {
    layer.protocol = &*it;
  }
  if (auto it = object.find("run"); it != object.end() && it->is_object()) layer.run = &*it;
  if (auto it = object.find("mpi_ranks"); it != object.end() && it->is_number_integer()) {
    layer.mpi_ranks = it->get<int>();
  }
  return layer;
}

struct Rule {
  Layer layer;
  const json* where_P = nullptr;
  const json* where_N = nullptr;
  bool used = false;
};

bool value_matches(const json* condition, double value) {
  if (condition == nullptr) return true;
  if (condition->is_number()) return condition->get<double>() == value;
  return std::any_of(condition->begin(), condition->end(),
                     [&](const json& v) { return v.is_number() && v.get<double>() == value; });
}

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

// Where a parameter's effective value was last set: layer index and pointer.
struct Origin {
  int layer = -1;
  std::string where;
};

class Builder {
 public:
  Builder(const json& doc, std::vector<CampaignIssue>& issues) : doc_(doc), issues_(issues) {
    schema_issue_pointers_.reserve(issues.size());
    for (const auto& issue : issues) schema_issue_pointers_.push_back(issue.where);
  }

  std::vector<CampaignState> build() {
    std::vector<CampaignState> states;
    if (!doc_.contains("states") && !doc_.contains("grid")) {
      add("/states", "missing: a campaign needs \"states\" or \"grid\" (or both)");
      return states;
    }
    const bool config_clean =
        clean("/run") && clean("/protocol") && clean("/overrides") && clean("/mpi_ranks");
    // Counted before anything is expanded: a grid of 10^8 jobs must not be built to be refused.
    if (const double jobs = counted_jobs(); jobs > static_cast<double>(kMaxCampaignJobs)) {
      add("", "expands to " + number_text(jobs) +
                  " simulations (states x mu_ext values x realizations); at most " +
                  std::to_string(kMaxCampaignJobs) +
                  " per campaign: split it into several campaigns");
      return states;
    }
    read_rules();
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
      if (auto state = layered_state(candidate)) states.push_back(std::move(*state));
    }
    for (const auto& rule : rules_) {
      if (!rule.used && config_clean && all_candidates_read_) {
        add(rule.layer.where + "/where",
            "matches no state of the campaign, found " +
                describe_value(doc_.at(json::json_pointer(rule.layer.where + "/where"))));
      }
    }
    return states;
  }

 private:
  /// Simulations the document asks for, counted from the sizes of its lists (no expansion;
  /// parts with the wrong shape count 0, the schema reports them).
  double counted_jobs() const {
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
    if (auto it = doc_.find("states"); it != doc_.end() && it->is_array()) {
      for (const auto& state : *it) {
        if (state.is_object()) jobs += mu_count(state);
      }
    }
    if (auto it = doc_.find("grid"); it != doc_.end()) {
      auto add_grid = [&](const json& grid) {
        if (grid.is_object()) jobs += size_of(grid, "P") * size_of(grid, "N") * mu_count(grid);
      };
      if (it->is_array()) {
        for (const auto& grid : *it) add_grid(grid);
      } else {
        add_grid(*it);
      }
    }
    const auto r = doc_.find("realizations");
    return jobs * (r != doc_.end() && r->is_number() ? std::max(1.0, r->get<double>()) : 1.0);
  }

  void add(std::string where, std::string message) {
    issues_.push_back({std::move(where), std::move(message)});
  }

  // True when the schema found nothing wrong at or below POINTER.
  bool clean(const std::string& pointer) const {
    return std::none_of(schema_issue_pointers_.begin(), schema_issue_pointers_.end(),
                        [&](const std::string& where) {
                          return where.empty() || where == pointer ||
                                 where.rfind(pointer + "/", 0) == 0;
                        });
  }

  void read_rules() {
    auto it = doc_.find("overrides");
    if (it == doc_.end() || !it->is_array() || !clean("/overrides")) return;
    for (std::size_t i = 0; i < it->size(); ++i) {
      const json& entry = (*it)[i];
      Rule rule;
      rule.layer = layer_of(entry, "/overrides/" + std::to_string(i));
      const json& where = entry.at("where");
      if (auto p = where.find("P"); p != where.end()) rule.where_P = &*p;
      if (auto n = where.find("N"); n != where.end()) rule.where_N = &*n;
      rules_.push_back(std::move(rule));
    }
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

 public:
  const BackendSettings& backend_settings() const { return settings_; }

 private:
  std::vector<double> expand_mu_ext(const Candidate& c) {
    std::vector<double> values;
    const json& spec = *c.mu_ext;
    if (spec.is_array()) {
      for (const auto& v : spec) values.push_back(v.get<double>() == 0.0 ? 0.0 : v.get<double>());
    } else {
      const double from = spec.at("from").get<double>();
      const double to = spec.at("to").get<double>();
      const int count = spec.at("count").get<int>();
      const bool log = spec.value("spacing", std::string("linear")) == "log";
      if (count == 1 && from != to) {
        add(c.mu_where + "/count", "must be >= 2 when from (" + number_text(from) +
                                       ") differs from to (" + number_text(to) + "), found 1");
        return {};
      }
      if (count > 1 && to <= from) {
        add(c.mu_where + "/to",
            "must be > from (" + number_text(from) + "), found " + number_text(to));
        return {};
      }
      if (log && from <= 0) {
        add(c.mu_where + "/from",
            "must be > 0 for \"spacing\": \"log\", found " + number_text(from));
        return {};
      }
      for (int i = 0; i < count; ++i) {
        const double t = count == 1 ? 0.0 : static_cast<double>(i) / (count - 1);
        double v = log ? from * std::pow(to / from, t) : from + (to - from) * t;
        if (i == 0)
          v = from;
        else if (i == count - 1)
          v = to;
        else
          v = round_significant(v, kRangeDigits);
        values.push_back(v);
      }
    }
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    if (auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end()) {
      add(c.mu_where, "duplicate mu_ext value " + number_text(*dup) +
                          (spec.is_array() ? "" : " after rounding to 6 significant digits") +
                          "; expected unique values");
      return {};
    }
    return sorted;
  }

  std::optional<CampaignState> layered_state(const Candidate& c) {
    std::vector<Layer> layers;
    layers.push_back(layer_of(doc_, ""));
    for (auto& rule : rules_) {
      if (value_matches(rule.where_P, c.P) &&
          value_matches(rule.where_N, static_cast<double>(c.N))) {
        rule.used = true;
        layers.push_back(rule.layer);
      }
    }
    if (c.own) layers.push_back(*c.own);

    json protocol = to_json(ProtocolParams{});
    json run = to_json(RunParams{});
    std::map<std::string, Origin> origins;
    int mpi_ranks = 1;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      const Layer& layer = layers[i];
      const int index = static_cast<int>(i);
      if (layer.protocol != nullptr) {
        protocol.merge_patch(*layer.protocol);
        for (const auto& [key, unused] : layer.protocol->items()) {
          origins["protocol/" + key] = {index, layer.where + "/protocol/" + key};
        }
      }
      if (layer.run != nullptr) {
        run.merge_patch(*layer.run);
        for (const auto& [key, value] : layer.run->items()) {
          origins["run/" + key] = {index, layer.where + "/run/" + key};
        }
      }
      if (layer.mpi_ranks) mpi_ranks = *layer.mpi_ranks;
    }
    // Step counts may be written as 8e8; the job document wants integers.
    for (const char* key : {"sample_interval", "min_steps", "max_steps", "checkpoint_interval"}) {
      if (run[key].is_number_float()) run[key] = static_cast<std::int64_t>(run[key].get<double>());
    }

    const std::size_t before = issues_.size();
    check_order(c, origins, protocol, "protocol/d_min", "protocol/d_max");
    check_order(c, origins, run, "run/min_steps", "run/max_steps");
    check_order(c, origins, run, "run/sample_interval", "run/max_steps");
    if (auto issue = size_class_issue(settings_.slurm, c.N)) add(c.N_where, *issue);
    std::vector<double> mu_ext;
    if (c.mu_ext != nullptr) mu_ext = expand_mu_ext(c);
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
    state.mpi_ranks = mpi_ranks;
    const auto r = doc_.find("realizations");
    state.isotropic =
        isotropic_count(c.isotropic, r != doc_.end() && r->is_number_integer() ? r->get<int>() : 1);
    try {
      state.protocol = protocol_from_json(protocol, c.where + "/protocol");
      state.run = run_from_json(run, c.where + "/run");
      state.isotropic_run = state.run;
      if (c.isotropic != nullptr && c.isotropic->is_object() && c.isotropic->contains("run")) {
        json iso_run = run;
        iso_run.merge_patch(c.isotropic->at("run"));
        for (const char* key :
             {"sample_interval", "min_steps", "max_steps", "checkpoint_interval"}) {
          if (iso_run[key].is_number_float())
            iso_run[key] = static_cast<std::int64_t>(iso_run[key].get<double>());
        }
        state.isotropic_run = run_from_json(iso_run, c.where + "/isotropic/run");
      }
    } catch (const SpecError& e) {
      add(e.pointer(), e.message());
      return std::nullopt;
    }
    return state;
  }

  // LOW_KEY's value must be <= HIGH_KEY's ("run/min_steps" <= "run/max_steps"). Blames the
  // more specific of the two settings, or the state when both are defaults.
  void check_order(const Candidate& c, const std::map<std::string, Origin>& origins,
                   const json& values, const std::string& low_key, const std::string& high_key) {
    auto field = [](const std::string& key) { return key.substr(key.find('/') + 1); };
    const json& low = values.at(field(low_key));
    const json& high = values.at(field(high_key));
    if (low.get<double>() <= high.get<double>()) return;
    auto origin = [&](const std::string& key) {
      auto it = origins.find(key);
      return it == origins.end() ? Origin{-1, ""} : it->second;
    };
    const Origin low_origin = origin(low_key);
    const Origin high_origin = origin(high_key);
    auto source = [&](const Origin& o) {
      return o.layer < 0 ? std::string("default") : "set at " + o.where;
    };
    if (low_origin.layer >= high_origin.layer) {
      add(low_origin.layer < 0 ? c.where : low_origin.where,
          "must be <= " + field(high_key) + " (" + high.dump() + ", " + source(high_origin) +
              "), found " + low.dump());
    } else {
      add(high_origin.where, "must be >= " + field(low_key) + " (" + low.dump() + ", " +
                                 source(low_origin) + "), found " + high.dump());
    }
  }

  const json& doc_;
  std::vector<CampaignIssue>& issues_;
  std::vector<std::string> schema_issue_pointers_;
  std::vector<Rule> rules_;
  BackendSettings settings_;
  bool all_candidates_read_ = true;  ///< no state or grid was skipped for schema issues
};

// The seed of realization REALIZATION at MU of STATE: derive_seed, salted until it differs from
// the seeds of the realizations before it at the same point.
std::uint32_t point_seed(const CampaignState& state, std::uint64_t campaign_seed, double mu,
                         int realization) {
  std::vector<std::uint32_t> point_seeds;
  std::uint32_t seed = 0;
  for (int r = 0; r <= realization; ++r) {
    std::uint32_t salt = 0;
    seed = derive_seed(campaign_seed, state.P, state.N, mu, r, salt);
    while (std::find(point_seeds.begin(), point_seeds.end(), seed) != point_seeds.end()) {
      seed = derive_seed(campaign_seed, state.P, state.N, mu, r, ++salt);
    }
    point_seeds.push_back(seed);
  }
  return seed;
}

PlannedJob point_job(const CampaignState& state, std::size_t state_index,
                     const PointIdentity& identity, double mu, int realization,
                     std::uint32_t seed) {
  PlannedJob job;
  job.state_index = state_index;
  job.realization = realization;
  job.spec.N = state.N;
  job.spec.P = state.P;
  job.spec.mu_ext = mu;
  job.spec.seed = seed;
  job.spec.mpi_ranks = state.mpi_ranks;
  job.spec.protocol = state.protocol;
  job.spec.run = state.run;
  job.job_id = identity.job_id(mu, seed);
  job.spec.job_id = job.job_id;
  job.cost = job_cost(job.spec);
  return job;
}

PointIdentity state_identity_of(const CampaignState& state) {
  JobSpec state_spec;
  state_spec.N = state.N;
  state_spec.P = state.P;
  state_spec.protocol = state.protocol;
  state_spec.run = state.run;
  return PointIdentity(job_identity(state_spec));
}

std::vector<PlannedJob> expand_jobs(const std::vector<CampaignState>& states,
                                    std::uint64_t campaign_seed, int realizations,
                                    std::vector<CampaignIssue>& issues) {
  std::vector<PlannedJob> jobs;
  std::size_t total = 0;
  for (const auto& state : states)
    total += state.mu_ext.size() * static_cast<std::size_t>(realizations) +
             static_cast<std::size_t>(state.isotropic);
  jobs.reserve(total);
  std::unordered_map<std::string, std::size_t> by_id;
  by_id.reserve(total);
  for (std::size_t s = 0; s < states.size(); ++s) {
    const CampaignState& state = states[s];
    // Every job of a state shares protocol and run; only N, P, mu_ext and seed differ
    // (job_identity of each spec gives the same document, which the tests check).
    const PointIdentity state_identity = state_identity_of(state);
    for (double mu : state.mu_ext) {
      std::vector<std::uint32_t> point_seeds;
      for (int r = 0; r < realizations; ++r) {
        std::uint32_t salt = 0;
        std::uint32_t seed = derive_seed(campaign_seed, state.P, state.N, mu, r, salt);
        while (std::find(point_seeds.begin(), point_seeds.end(), seed) != point_seeds.end()) {
          seed = derive_seed(campaign_seed, state.P, state.N, mu, r, ++salt);
        }
        point_seeds.push_back(seed);
        PlannedJob job = point_job(state, s, state_identity, mu, r, seed);
        if (auto [it, inserted] = by_id.emplace(job.job_id, jobs.size()); !inserted) {
          issues.push_back({state.where, "job identity " + job.job_id + " of mu_ext=" +
                                             number_text(mu) + " collides with job " +
                                             std::to_string(it->second) + "; change the seed"});
        }
        jobs.push_back(std::move(job));
      }
    }
    // The state's jamming reference: isotropic jobs at its (P, N), seeded apart from the shear
    // jobs (a salt of their own), with "kind" in their identity.
    std::vector<std::uint32_t> iso_seeds;
    for (int r = 0; r < state.isotropic; ++r) {
      std::uint32_t salt = kIsotropicSalt;
      std::uint32_t seed = derive_seed(campaign_seed, state.P, state.N, 0.0, r, salt);
      while (std::find(iso_seeds.begin(), iso_seeds.end(), seed) != iso_seeds.end()) {
        seed = derive_seed(campaign_seed, state.P, state.N, 0.0, r, ++salt);
      }
      iso_seeds.push_back(seed);
      PlannedJob job;
      job.state_index = s;
      job.realization = r;
      job.spec.N = state.N;
      job.spec.P = state.P;
      job.spec.protocol = state.protocol;
      job.spec.run = state.isotropic_run;
      job.spec.kind = JobKind::isotropic;
      job.spec.mu_ext = 0.0;
      job.spec.seed = seed;
      job.spec.mpi_ranks = state.mpi_ranks;
      job.job_id = job_id_from_identity(job_identity(job.spec));
      job.spec.job_id = job.job_id;
      job.cost = job_cost(job.spec);
      if (auto [it, inserted] = by_id.emplace(job.job_id, jobs.size()); !inserted) {
        issues.push_back({state.where, "job identity " + job.job_id +
                                           " of an isotropic job collides with job " +
                                           std::to_string(it->second) + "; change the seed"});
      }
      jobs.push_back(std::move(job));
    }
  }
  return jobs;
}

// Finds keys named twice in one object: the parser keeps the last value silently, which would
// drop, say, the first of two "mu_ext" lists without a word.
class DuplicateKeyFinder : public json::json_sax_t {
 public:
  const std::vector<std::string>& duplicates() const { return duplicates_; }

  bool null() override { return value_done(); }
  bool boolean(bool) override { return value_done(); }
  bool number_integer(number_integer_t) override { return value_done(); }
  bool number_unsigned(number_unsigned_t) override { return value_done(); }
  bool number_float(number_float_t, const string_t&) override { return value_done(); }
  bool string(string_t&) override { return value_done(); }
  bool binary(binary_t&) override { return value_done(); }
  bool start_object(std::size_t) override {
    stack_.push_back({true, {}, {}, 0});
    return true;
  }
  bool key(string_t& name) override {
    Frame& frame = stack_.back();
    frame.key = name;
    if (!frame.keys.insert(name).second) duplicates_.push_back(pointer());
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return value_done();
  }
  bool start_array(std::size_t) override {
    stack_.push_back({false, {}, {}, 0});
    return true;
  }
  bool end_array() override {
    stack_.pop_back();
    return value_done();
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };
  bool value_done() {
    if (!stack_.empty() && !stack_.back().object) ++stack_.back().index;
    return true;
  }
  std::string pointer() const {
    std::string out;
    for (const auto& frame : stack_) {
      out +=
          "/" + (frame.object ? escape_json_pointer_token(frame.key) : std::to_string(frame.index));
    }
    return out;
  }
  std::vector<Frame> stack_;
  std::vector<std::string> duplicates_;
};

enum class Expansion { jobs, states_only };

Campaign build_campaign(const json& doc, const std::string& source,
                        std::vector<CampaignIssue> issues, Expansion expansion = Expansion::jobs) {
  for (auto& issue : campaign_detail::schema_issues(doc)) issues.push_back(std::move(issue));
  if (!doc.is_object()) throw CampaignError(source, std::move(issues));
  Builder builder(doc, issues);
  std::vector<CampaignState> states = builder.build();
  if (!issues.empty()) {
    // States that inherit the same bad setting report it once.
    std::vector<CampaignIssue> unique;
    for (auto& issue : issues) {
      const bool seen = std::any_of(unique.begin(), unique.end(), [&](const CampaignIssue& u) {
        return u.where == issue.where && u.message == issue.message;
      });
      if (!seen) unique.push_back(std::move(issue));
    }
    issues = std::move(unique);
    std::stable_sort(issues.begin(), issues.end(),
                     [](const auto& a, const auto& b) { return pointer_less(a.where, b.where); });
    throw CampaignError(source, std::move(issues));
  }
  Campaign campaign;
  campaign.name = doc.at("name").get<std::string>();
  campaign.file = source;
  campaign.seed = doc.at("seed").get<std::uint64_t>();
  campaign.realizations = doc.value("realizations", 1);
  campaign.document = doc;
  campaign.backend = doc.value("backend", json::object());
  campaign.settings = builder.backend_settings();
  campaign.states = std::move(states);
  if (expansion == Expansion::states_only) return campaign;
  campaign.jobs = expand_jobs(campaign.states, campaign.seed, campaign.realizations, issues);
  if (!issues.empty()) throw CampaignError(source, std::move(issues));
  return campaign;
}

// Offset of the first number token spelled TOKEN in TEXT outside string literals (the start
// of TEXT if there is none).
std::size_t number_token_offset(const std::string& text, const std::string& token) {
  if (token.empty()) return 0;
  auto is_number_char = [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '+' || c == '.' ||
           c == 'e' || c == 'E';
  };
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      continue;
    }
    if ((i == 0 || !is_number_char(text[i - 1])) && text.compare(i, token.size(), token) == 0 &&
        (i + token.size() == text.size() || !is_number_char(text[i + token.size()]))) {
      return i;
    }
  }
  return 0;
}

}  // namespace

bool has_placement(const Campaign& campaign) {
  return std::any_of(campaign.states.begin(), campaign.states.end(), [](const CampaignState& s) {
    return !s.I_target.empty() || s.arrest_boundary.has_value();
  });
}

PlannedJob planned_job(const Campaign& campaign, std::size_t state_index, double mu_ext,
                       int realization) {
  const CampaignState& state = campaign.states.at(state_index);
  if (realization < 0 || !(mu_ext >= 0)) {
    throw std::invalid_argument("planned_job: realization and mu_ext must be >= 0");
  }
  const double mu = mu_ext == 0.0 ? 0.0 : mu_ext;
  return point_job(state, state_index, state_identity_of(state), mu, realization,
                   point_seed(state, campaign.seed, mu, realization));
}

CampaignError::CampaignError(std::string file, std::vector<CampaignIssue> issues)
    : std::runtime_error(format_issues(file, issues)),
      file_(std::move(file)),
      issues_(std::move(issues)) {}

Campaign campaign_from_json(const nlohmann::json& doc, const std::string& source) {
  return build_campaign(doc, source, {});
}

Campaign campaign_states_from_json(const nlohmann::json& doc, const std::string& source) {
  return build_campaign(doc, source, {}, Expansion::states_only);
}

Campaign campaign_from_text(const std::string& text, const std::string& source) {
  if (auto at = json_depth_exceeded_at(text)) {
    throw CampaignError(source,
                        {{line_and_column(text, *at), "not valid JSON: " + json_depth_message()}});
  }
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t offset = e.byte == 0 ? 0 : e.byte - 1;
    throw CampaignError(source,
                        {{line_and_column(text, offset), "not valid JSON: " + syntax_message(e)}});
  } catch (const json::out_of_range& e) {
    // A number beyond the range of a double (1e400): the parser names the token, not where it
    // is; the first token of that spelling is the one it stopped at.
    const std::string what = e.what();
    std::string token;
    if (auto open = what.find('\''); open != std::string::npos) {
      if (auto close = what.find('\'', open + 1); close != std::string::npos) {
        token = what.substr(open + 1, close - open - 1);
      }
    }
    throw CampaignError(source, {{line_and_column(text, number_token_offset(text, token)),
                                  "not valid JSON: number " + token +
                                      " is out of range; expected a finite number of magnitude "
                                      "below 1.8e308"}});
  }
  DuplicateKeyFinder finder;
  json::sax_parse(text, &finder);
  std::vector<CampaignIssue> issues;
  for (const auto& where : finder.duplicates()) {
    issues.push_back({where,
                      "duplicate key; expected each key once in an object (only the last "
                      "value would be used)"});
  }
  return build_campaign(doc, source, std::move(issues));
}

Campaign load_campaign(const std::filesystem::path& file) {
  const std::string name = file.string();
  auto fail = [&](const std::string& message) -> CampaignError {
    return CampaignError(name, {{"", message}});
  };
  // Only a regular file of bounded size: a directory, a FIFO (which would block) or a device
  // such as /dev/zero (which never ends) is refused before anything is read.
  struct stat st {};
  if (::stat(name.c_str(), &st) != 0) {
    throw fail(std::string("cannot open for reading: ") + std::strerror(errno));
  }
  auto kind_of = [](mode_t mode) -> std::string {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
  };
  if (!S_ISREG(st.st_mode)) {
    throw fail("is " + kind_of(st.st_mode) + "; expected a campaign JSON file");
  }
  const int fd = ::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw fail(std::string("cannot open for reading: ") + std::strerror(errno));
  std::string text;
  bool too_big = false;
  int read_errno = 0;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    read_errno = EINVAL;
  } else {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        read_errno = errno;
        break;
      }
      if (n == 0) break;
      if (text.size() + static_cast<std::size_t>(n) > kMaxCampaignBytes) {
        too_big = true;
        break;
      }
      text.append(buf, static_cast<std::size_t>(n));
    }
  }
  ::close(fd);
  if (read_errno != 0) throw fail(std::string("cannot read: ") + std::strerror(read_errno));
  if (too_big) {
    throw fail("larger than " + std::to_string(kMaxCampaignBytes >> 20) +
               " MiB; expected a campaign JSON file (a real one is a few kB)");
  }
  return campaign_from_text(text, name);
}

}  // namespace rheo

#include "rheo/placement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>

namespace rheo {
namespace {

std::string fmt(double value) {
  return placement_number(value);
}

double on_grid(double mu) {
  return std::round(mu / kMuExtResolution) * kMuExtResolution;
}

bool is_open(JobStatus status) {
  return status == JobStatus::pending || status == JobStatus::running;
}

// Every run at one mu_ext of the state, whatever made it.
struct Point {
  double mu = 0;
  std::vector<double> I, I_err;  ///< of the runs that are done
  /// I and error of the done run of the lowest realization: the probe that decides whether
  /// the point reaches a target (later realizations do not undo a decision).
  int first_realization = -1;
  double first_I = 0, first_I_err = 0;
  int arrested = 0;
  int box_guard = 0;
  int unusable = 0;  ///< non_simple_shear, not_steady, failed
  int open = 0;
  int flowing = 0;  ///< results that did not arrest (done, not_steady, non_simple_shear, box_guard)
  std::set<int> realizations;
  std::string unusable_reason;

  bool has_I() const { return !I.empty(); }
  double mean_I() const {
    double sum = 0;
    for (double v : I) sum += v;
    return sum / static_cast<double>(I.size());
  }
  double mean_I_err() const {
    double sum = 0;
    for (double e : I_err) sum += e * e;
    return std::sqrt(sum) / static_cast<double>(I_err.size());
  }
};

std::map<double, Point> points_of(const std::vector<PlacementRun>& runs) {
  std::map<double, Point> points;
  std::set<std::string> seen;
  for (const auto& run : runs) {
    if (!seen.insert(run.job_id).second) continue;
    Point& p = points[run.mu_ext];
    p.mu = run.mu_ext;
    p.realizations.insert(run.realization);
    switch (run.status) {
      case JobStatus::pending:
      case JobStatus::running:
        ++p.open;
        break;
      case JobStatus::done:
        ++p.flowing;
        if (run.I && std::isfinite(*run.I) && *run.I > 0) {
          p.I.push_back(*run.I);
          p.I_err.push_back(run.I_err && std::isfinite(*run.I_err) ? *run.I_err : 0.0);
          if (p.first_realization < 0 || run.realization < p.first_realization) {
            p.first_realization = run.realization;
            p.first_I = p.I.back();
            p.first_I_err = p.I_err.back();
          }
        }
        break;
      case JobStatus::arrested:
        ++p.arrested;
        break;
      case JobStatus::box_guard:
        ++p.box_guard;
        ++p.flowing;
        break;
      case JobStatus::non_simple_shear:
      case JobStatus::not_steady:
        // It flows and its I still places the bracket, but it never reaches a target.
        ++p.flowing;
        ++p.unusable;
        if (p.unusable_reason.empty()) p.unusable_reason = to_string(run.status);
        if (run.I && std::isfinite(*run.I) && *run.I > 0) {
          p.I.push_back(*run.I);
          p.I_err.push_back(run.I_err && std::isfinite(*run.I_err) ? *run.I_err : 0.0);
        }
        break;
      case JobStatus::failed:
        ++p.unusable;
        if (p.unusable_reason.empty()) {
          p.unusable_reason = "failed" + (run.reason.empty() ? "" : ": " + run.reason);
        }
        break;
    }
  }
  return points;
}

bool exists_at(const std::map<double, Point>& points, double mu) {
  for (const auto& [m, p] : points) {
    if (std::abs(m - mu) < 0.5 * kMuExtResolution) return true;
  }
  return false;
}

// The secant variable: mu_ext is close to linear in I^kGuessExponent (the initial guess's
// form mu_c + A I^0.45), much closer than in ln I near arrest.
constexpr double kGuessExponent = 0.45;
double secant_variable(double I) {
  return std::pow(I, kGuessExponent);
}

// Slope d mu_ext / d I^0.45 through two flowing points, when positive (I grows with mu_ext).
std::optional<double> secant_slope(const Point& a, const Point& b) {
  const double du = secant_variable(b.mean_I()) - secant_variable(a.mean_I());
  if (a.mu == b.mu || du == 0) return std::nullopt;
  const double slope = (b.mu - a.mu) / du;
  if (!(slope > 0) || !std::isfinite(slope)) return std::nullopt;
  return slope;
}

// mu_ext where the relation through FROM reaches I*: along SLOPE when known, else by shifting
// the initial guess so that it passes through FROM.
double extrapolate(const Point& from, std::optional<double> slope, double target) {
  if (slope) {
    return from.mu + *slope * (secant_variable(target) - secant_variable(from.mean_I()));
  }
  return from.mu + initial_mu_ext_guess(target) - initial_mu_ext_guess(from.mean_I());
}

PlacementOutcome place_target(const CampaignState& state, int realizations, double target,
                              const std::vector<PlacementRun>& runs,
                              const std::map<double, Point>& points,
                              std::vector<PlacementRequest>& requests) {
  PlacementOutcome out;
  out.target = target;
  const double tolerance = state.I_tolerance * target;

  // Reached: a point whose probe's I is within tolerance, its error included.
  const Point* best = nullptr;
  for (const auto& [mu, p] : points) {
    if (p.first_realization < 0 || p.arrested > 0) continue;  // no done run there
    if (std::abs(p.first_I - target) + p.first_I_err > tolerance) continue;
    if (best == nullptr ||
        std::abs(std::log(p.first_I / target)) < std::abs(std::log(best->first_I / target))) {
      best = &p;
    }
  }
  // Once further realizations were made for the target at one point, it stays there.
  for (const auto& run : runs) {
    if (run.role == PlacementRole::realization && run.target == target) {
      if (const auto it = points.find(run.mu_ext); it != points.end()) best = &it->second;
      break;
    }
  }
  std::set<std::string> probe_jobs, open_probes;
  std::optional<std::string> unusable;
  for (const auto& run : runs) {
    if (run.role != PlacementRole::probe || run.target != target) continue;
    if (is_open(run.status)) {
      open_probes.insert(run.job_id);
      continue;
    }
    probe_jobs.insert(run.job_id);
    if (run.status == JobStatus::failed) {
      unusable = "the probe at mu_ext=" + fmt(run.mu_ext) + " ended " + to_string(run.status) +
                 (run.reason.empty() ? "" : " (" + run.reason + ")");
    }
  }
  out.probes = static_cast<int>(probe_jobs.size());

  // Bracket: the largest mu_ext below the target (arrested or slower) under the smallest above.
  const Point* hi = nullptr;
  for (const auto& [mu, p] : points) {
    const bool above = (p.has_I() && p.arrested == 0 && p.mean_I() > target) ||
                       (p.box_guard > 0 && !p.has_I() && p.arrested == 0);
    if (above) {
      hi = &p;
      break;
    }
  }
  const Point* lo = nullptr;
  for (const auto& [mu, p] : points) {
    if (hi != nullptr && mu >= hi->mu) break;
    if (p.arrested > 0 && !p.has_I()) lo = &p;
    if (p.has_I() && p.mean_I() < target) lo = &p;
  }
  if (lo) out.lo = lo->mu;
  if (hi) out.hi = hi->mu;

  if (best != nullptr) {
    out.status = PlacementStatus::reached;
    out.mu_ext = best->mu;
    out.I = best->mean_I();
    out.I_err = best->mean_I_err();
    for (int r = 0; r < realizations; ++r) {
      if (!best->realizations.count(r)) {
        requests.push_back({best->mu, r, PlacementRole::realization, target});
      }
    }
    return out;
  }
  if (!open_probes.empty()) {
    out.reason = "waiting for a probe";
    return out;
  }
  auto closest = [&]() -> std::string {
    const Point* near = nullptr;
    for (const auto& [mu, p] : points) {
      if (!p.has_I()) continue;
      if (near == nullptr ||
          std::abs(std::log(p.mean_I() / target)) < std::abs(std::log(near->mean_I() / target))) {
        near = &p;
      }
    }
    if (near == nullptr) return "; no probe flowed";
    return "; closest I=" + fmt(near->mean_I()) + " +- " + fmt(near->mean_I_err()) +
           " at mu_ext=" + fmt(near->mu);
  };
  auto unreachable = [&](std::string why) {
    out.status = PlacementStatus::unreachable;
    out.reason = std::move(why);
    return out;
  };
  if (unusable) return unreachable(*unusable);
  if (out.probes >= state.max_probes) {
    return unreachable("not within " + fmt(100 * state.I_tolerance) + "% after " +
                       std::to_string(out.probes) + " probes (max_probes)" + closest());
  }

  // Next probe: secant on I^0.45 inside the bracket, extrapolation from the nearest flowing
  // points outside it, the initial guess when the state has no run.
  std::vector<const Point*> flowing;
  for (const auto& [mu, p] : points) {
    if (p.has_I() && p.arrested == 0) flowing.push_back(&p);
  }
  double x = 0;
  const bool lo_flows = lo != nullptr && lo->has_I();
  const bool hi_flows = hi != nullptr && hi->has_I();
  if (lo_flows && hi_flows) {
    x = extrapolate(*lo, secant_slope(*lo, *hi), target);
  } else if (hi_flows) {
    const Point* next = nullptr;
    for (const Point* p : flowing) {
      if (p->mu > hi->mu) {
        next = p;
        break;
      }
    }
    x = extrapolate(*hi, next ? secant_slope(*hi, *next) : std::nullopt, target);
  } else if (lo_flows) {
    const Point* previous = nullptr;
    for (const Point* p : flowing) {
      if (p->mu < lo->mu) previous = p;
    }
    x = extrapolate(*lo, previous ? secant_slope(*previous, *lo) : std::nullopt, target);
  } else if (lo != nullptr && hi != nullptr) {
    x = 0.5 * (lo->mu + hi->mu);  // arrested below, box guard above
  } else if (lo != nullptr) {
    x = std::max(initial_mu_ext_guess(target), lo->mu + std::max(0.02, 0.25 * lo->mu));
  } else if (hi != nullptr) {
    x = std::min(initial_mu_ext_guess(target), 0.75 * hi->mu);
  } else {
    x = initial_mu_ext_guess(target);
  }
  // Stay strictly inside the bracket, away from its ends; against an arrested end the secant
  // knows nothing of the arrest, so bisect there.
  if (lo != nullptr && hi != nullptr) {
    const double width = hi->mu - lo->mu;
    if (!lo_flows && hi_flows && width <= kArrestGap) {
      return unreachable("below the smallest I that flows: I=" + fmt(hi->mean_I()) +
                         " at mu_ext=" + fmt(hi->mu) + ", arrested at mu_ext=" + fmt(lo->mu));
    }
    if (!lo_flows && x < lo->mu + 0.1 * width) x = 0.5 * (lo->mu + hi->mu);
    x = std::clamp(x, lo->mu + 0.1 * width, hi->mu - 0.1 * width);
  } else if (lo != nullptr) {
    x = std::max(x, lo->mu + 0.005);
  } else if (hi != nullptr) {
    x = std::clamp(x, 0.5 * hi->mu, hi->mu - 0.005);
  }
  if (!std::isfinite(x)) x = initial_mu_ext_guess(target);
  x = std::max(on_grid(x), kMuExtResolution);
  if (const auto shared = points.find(x);
      shared != points.end() && !shared->second.has_I() && shared->second.open > 0) {
    // Another target's probe is already running there: share it.
    requests.push_back({x, 0, PlacementRole::probe, target});
    out.reason = "waiting for the probe at mu_ext=" + fmt(x);
    return out;
  }
  if (exists_at(points, x) && lo != nullptr && hi != nullptr &&
      hi->mu - lo->mu > 2.5 * kMuExtResolution) {
    x = on_grid(0.5 * (lo->mu + hi->mu));
  }
  if (exists_at(points, x)) {
    return unreachable("the bracket mu_ext in [" + fmt(lo ? lo->mu : 0) + ", " +
                       fmt(hi ? hi->mu : kMaxProbeMuExt) + "] is at the mu_ext resolution " +
                       fmt(kMuExtResolution) + closest());
  }
  if (x > kMaxProbeMuExt) {
    return unreachable("every probe up to mu_ext=" + fmt(lo ? lo->mu : kMaxProbeMuExt) +
                       (lo && !lo->has_I() ? " arrests" : " stays below the target") + closest());
  }
  requests.push_back({x, 0, PlacementRole::probe, target});
  out.reason = "probing mu_ext=" + fmt(x);
  return out;
}

PlacementOutcome place_boundary(const CampaignState& state, const ArrestBoundarySearch& search,
                                const std::vector<PlacementRun>& runs,
                                const std::map<double, Point>& points,
                                std::vector<PlacementRequest>& requests) {
  PlacementOutcome out;
  out.arrest_boundary = true;
  // A point arrests when any realization arrested; it flows when search.realizations runs have
  // a result and none arrested.
  const Point* lo = nullptr;
  for (const auto& [mu, p] : points) {
    if (p.arrested > 0) lo = &p;
  }
  const Point* hi = nullptr;
  for (const auto& [mu, p] : points) {
    if (lo != nullptr && mu <= lo->mu) continue;
    if (p.arrested == 0 && p.flowing >= search.realizations) {
      hi = &p;
      break;
    }
  }
  if (lo) out.lo = lo->mu;
  if (hi) out.hi = hi->mu;
  std::set<double> probed;
  bool waiting = false;
  for (const auto& run : runs) {
    if (run.role != PlacementRole::arrest) continue;
    const Point& p = points.at(run.mu_ext);
    const bool resolved = p.arrested > 0 || p.flowing >= search.realizations;
    if (resolved) probed.insert(run.mu_ext);
    if (!resolved && is_open(run.status)) waiting = true;
  }
  out.probes = static_cast<int>(probed.size());
  if (lo != nullptr && hi != nullptr && hi->mu - lo->mu <= search.tolerance + 1e-12) {
    out.status = PlacementStatus::reached;
    out.mu_ext = 0.5 * (lo->mu + hi->mu);
    return out;
  }
  if (waiting) {
    out.reason = "waiting for a probe";
    return out;
  }
  auto unreachable = [&](std::string why) {
    out.status = PlacementStatus::unreachable;
    out.reason = std::move(why);
    return out;
  };
  if (out.probes >= search.max_probes) {
    return unreachable("bracket still wider than " + fmt(search.tolerance) + " after " +
                       std::to_string(out.probes) + " probes (max_probes)");
  }
  const double step = std::max(4 * search.tolerance, 0.25 * (hi ? hi->mu : lo ? lo->mu : 0.2));
  double x = 0;
  if (lo != nullptr && hi != nullptr) {
    x = 0.5 * (lo->mu + hi->mu);
  } else if (hi != nullptr) {
    x = hi->mu - step;
  } else if (lo != nullptr) {
    x = lo->mu + step;
  } else {
    x = peyneau_roux_mu_c(static_cast<double>(state.N));
  }
  x = on_grid(x);
  if (x < kMuExtResolution) return unreachable("flows down to mu_ext=" + fmt(hi ? hi->mu : 0));
  if (x > kMaxProbeMuExt) {
    return unreachable("arrests up to mu_ext=" + fmt(lo ? lo->mu : kMaxProbeMuExt));
  }
  if (lo != nullptr && hi != nullptr && (x <= lo->mu || x >= hi->mu)) {
    out.status = PlacementStatus::reached;  // the bracket is at the mu_ext resolution
    out.mu_ext = 0.5 * (lo->mu + hi->mu);
    return out;
  }
  const auto at = points.find(x);
  for (int r = 0; r < search.realizations; ++r) {
    if (at == points.end() || !at->second.realizations.count(r)) {
      requests.push_back({x, r, PlacementRole::arrest, 0});
    }
  }
  out.reason = "probing mu_ext=" + fmt(x);
  if (requests.empty() && at != points.end()) {
    // Every realization exists but the point is neither arrested nor flowing: some failed.
    return unreachable(
        "the probe at mu_ext=" + fmt(x) + " has no usable result (" +
        (at->second.unusable_reason.empty() ? "unknown" : at->second.unusable_reason) + ")");
  }
  return out;
}

}  // namespace

std::string to_string(PlacementRole role) {
  switch (role) {
    case PlacementRole::grid:
      return "grid";
    case PlacementRole::probe:
      return "probe";
    case PlacementRole::realization:
      return "realization";
    case PlacementRole::arrest:
      return "arrest";
  }
  return "grid";
}

PlacementRole placement_role_from_string(const std::string& text) {
  for (auto role : {PlacementRole::grid, PlacementRole::probe, PlacementRole::realization,
                    PlacementRole::arrest}) {
    if (to_string(role) == text) return role;
  }
  throw std::invalid_argument("unknown placement role '" + text + "'");
}

std::string to_string(PlacementStatus status) {
  switch (status) {
    case PlacementStatus::searching:
      return "searching";
    case PlacementStatus::reached:
      return "reached";
    case PlacementStatus::unreachable:
      return "unreachable";
  }
  return "searching";
}

PlacementStatus placement_status_from_string(const std::string& text) {
  for (auto status :
       {PlacementStatus::searching, PlacementStatus::reached, PlacementStatus::unreachable}) {
    if (to_string(status) == text) return status;
  }
  throw std::invalid_argument("unknown placement status '" + text + "'");
}

std::string placement_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value);
  return text;
}

double initial_mu_ext_guess(double I) {
  return 0.1 + 0.4 * std::pow(std::max(I, 0.0), 0.45);
}

double peyneau_roux_mu_c(double N) {
  return 0.091 + 2.87 / std::sqrt(std::max(N, 1.0));
}

StatePlacement place_state(const CampaignState& state, int realizations,
                           const std::vector<PlacementRun>& runs) {
  StatePlacement placement;
  const auto points = points_of(runs);
  for (double target : state.I_target) {
    placement.outcomes.push_back(
        place_target(state, realizations, target, runs, points, placement.requests));
  }
  if (state.arrest_boundary) {
    placement.outcomes.push_back(
        place_boundary(state, *state.arrest_boundary, runs, points, placement.requests));
  }
  std::vector<PlacementRequest> unique;
  for (const auto& request : placement.requests) {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const PlacementRequest& u) {
      return u.mu_ext == request.mu_ext && u.realization == request.realization &&
             u.role == request.role && u.target == request.target;
    });
    if (!seen) unique.push_back(request);
  }
  placement.requests = std::move(unique);
  return placement;
}

int expected_placement_runs(const CampaignState& state, int realizations) {
  int runs = static_cast<int>(state.I_target.size()) * (3 + std::max(0, realizations - 1));
  if (state.arrest_boundary) {
    const int steps = static_cast<int>(
        std::ceil(std::log2(0.2 / std::max(state.arrest_boundary->tolerance, 1e-6))));
    runs += (std::max(steps, 1) + 1) * state.arrest_boundary->realizations;
  }
  return runs;
}

}  // namespace rheo

// fit_rheology: per-(P, N) fits of mu(I) and phi(I), plus the pooled low-pressure fit; the
// grouping of points by state (state_groups.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <string>

#include "rheo/analysis.hpp"
#include "state_groups.hpp"

namespace rheo {
namespace analysis_detail {

bool same_pressure(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

std::vector<StateGroup> group_by_state(const std::vector<RheologyPoint>& points) {
  std::vector<std::size_t> order(points.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].P < points[b].P; });
  // Pressures equal to the tolerance become one value, then order by N within it.
  std::vector<double> canonical_P(points.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const double P = points[order[k]].P;
    canonical_P[order[k]] =
        (k > 0 && same_pressure(canonical_P[order[k - 1]], P)) ? canonical_P[order[k - 1]] : P;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (canonical_P[a] != canonical_P[b]) return canonical_P[a] < canonical_P[b];
    return points[a].N < points[b].N;
  });
  std::vector<StateGroup> groups;
  for (std::size_t idx : order) {
    if (groups.empty() || groups.back().P != canonical_P[idx] || groups.back().N != points[idx].N)
      groups.push_back({canonical_P[idx], points[idx].N, {}});
    groups.back().indices.push_back(idx);
  }
  for (auto& g : groups) std::sort(g.indices.begin(), g.indices.end());
  return groups;
}

const StateFit* find_state_fit(const std::vector<StateFit>& fits, double P, long long N) {
  for (const StateFit& f : fits)
    if (!f.pooled && f.N == N && same_pressure(f.P, P)) return &f;
  return nullptr;
}

}  // namespace analysis_detail

namespace {

using analysis_detail::StateGroup;

struct Selected {
  std::vector<double> I, mu, mu_err, phi, phi_err;
};

bool selectable(const RheologyPoint& p, const FitOptions& o) {
  if (!std::isfinite(p.I) || !std::isfinite(p.mu) || !std::isfinite(p.phi)) return false;
  if (!(p.I > o.I_min && p.I < o.I_max)) return false;
  return p.usable || o.include_unusable;
}

void append(Selected& s, const RheologyPoint& p) {
  s.I.push_back(p.I);
  s.mu.push_back(p.mu);
  s.mu_err.push_back(p.mu_err);
  s.phi.push_back(p.phi);
  s.phi_err.push_back(p.phi_err);
}

bool usable_errors(const std::vector<double>& err) {
  return !err.empty() &&
         std::all_of(err.begin(), err.end(), [](double e) { return std::isfinite(e) && e > 0; });
}

void add_note(PowerLawFit& fit, const std::string& note) {
  fit.message = fit.message.empty() ? note : fit.message + "; " + note;
}

PowerLawFit fit_observable(const std::vector<double>& I, const std::vector<double>& y,
                           const std::vector<double>& err, Sign sign,
                           std::optional<double> fixed_alpha, bool weighted, const char* name) {
  const bool use_weights = weighted && usable_errors(err);
  PowerLawFit fit =
      fit_power_law(I, y, use_weights ? err : std::vector<double>{}, sign, fixed_alpha);
  if (weighted && !use_weights && !I.empty())
    add_note(fit, std::string("unweighted: some ") + name + "_err missing or not > 0");
  return fit;
}

void fit_both(StateFit& row, const Selected& s, const FitOptions& o) {
  row.n_points = static_cast<int>(s.I.size());
  row.I_min = o.I_min;
  row.I_max = o.I_max;
  row.mu = fit_observable(s.I, s.mu, s.mu_err, Sign::plus, o.fixed_alpha_mu, o.weighted, "mu");
  row.phi =
      fit_observable(s.I, s.phi, s.phi_err, Sign::minus, o.fixed_alpha_phi, o.weighted, "phi");
}

void validate(const FitOptions& o) {
  char buf[200];
  if (!std::isfinite(o.I_min) || !std::isfinite(o.I_max) || !(o.I_min < o.I_max) ||
      !(o.I_max > 0)) {
    std::snprintf(buf, sizeof buf,
                  "fit options: I range (%g, %g) is empty: need finite I_min < I_max, I_max > 0",
                  o.I_min, o.I_max);
    throw std::invalid_argument(buf);
  }
  if (o.pooled_P_max && !(*o.pooled_P_max > 0)) {
    std::snprintf(buf, sizeof buf, "fit options: pooled P_max must be > 0, found %g",
                  *o.pooled_P_max);
    throw std::invalid_argument(buf);
  }
}

}  // namespace

std::vector<StateFit> fit_rheology(const std::vector<RheologyPoint>& points,
                                   const FitOptions& options) {
  validate(options);
  std::vector<StateFit> rows;
  Selected pooled;
  StateFit pooled_row;
  pooled_row.pooled = true;
  for (const StateGroup& group : analysis_detail::group_by_state(points)) {
    Selected selected;
    StateFit row;
    row.P = group.P;
    row.N = group.N;
    for (std::size_t idx : group.indices) {
      if (selectable(points[idx], options))
        append(selected, points[idx]);
      else
        ++row.n_excluded;
    }
    fit_both(row, selected, options);
    if (options.pooled_P_max && group.P < *options.pooled_P_max) {
      pooled_row.members.emplace_back(group.P, group.N);
      pooled_row.P = std::max(pooled_row.P, group.P);
      pooled_row.n_excluded += row.n_excluded;
      for (std::size_t k = 0; k < selected.I.size(); ++k) {
        pooled.I.push_back(selected.I[k]);
        pooled.mu.push_back(selected.mu[k]);
        pooled.mu_err.push_back(selected.mu_err[k]);
        pooled.phi.push_back(selected.phi[k]);
        pooled.phi_err.push_back(selected.phi_err[k]);
      }
    }
    rows.push_back(std::move(row));
  }
  if (pooled_row.members.size() >= 2) {
    fit_both(pooled_row, pooled, options);
    rows.push_back(std::move(pooled_row));
  }
  return rows;
}

}  // namespace rheo

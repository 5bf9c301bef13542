#include "rheo/cost_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>

#include "rheo/placement.hpp"

namespace rheo {
namespace {

constexpr double kSecantExponent = 0.45;

double clamp_steps(double steps, std::int64_t min_steps, std::int64_t max_steps) {
  return std::clamp(steps, static_cast<double>(min_steps), static_cast<double>(max_steps));
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// ln(steps) = a + b ln(I) by least squares; nullopt with fewer than two distinct I.
std::optional<std::pair<double, double>> log_fit(const std::vector<std::pair<double, double>>& xy) {
  if (xy.size() < 2) return std::nullopt;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : xy) {
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(xy.size());
  const double denominator = n * sxx - sx * sx;
  if (!(std::abs(denominator) > 1e-12)) return std::nullopt;
  const double b = (n * sxy - sx * sy) / denominator;
  return std::make_pair((sy - b * sx) / n, b);
}

// ln(steps) = a + b ln(I) + c ln(P) by least squares over (ln I, ln P, ln steps); nullopt
// unless the points span at least two I and two P (and are not degenerate).
std::optional<std::array<double, 3>> log_fit_in_I_and_P(
    const std::vector<std::array<double, 3>>& points) {
  if (points.size() < 3) return std::nullopt;
  // Normal equations of y = a + b x + c z, solved by Cramer's rule.
  double n = 0, sx = 0, sz = 0, sy = 0, sxx = 0, szz = 0, sxz = 0, sxy = 0, szy = 0;
  for (const auto& [x, z, y] : points) {
    n += 1;
    sx += x;
    sz += z;
    sy += y;
    sxx += x * x;
    szz += z * z;
    sxz += x * z;
    sxy += x * y;
    szy += z * y;
  }
  const double m[3][3] = {{n, sx, sz}, {sx, sxx, sxz}, {sz, sxz, szz}};
  const double r[3] = {sy, sxy, szy};
  auto det = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  const double d = det(m);
  // The spread of ln I and ln P must both be real: d is n^3 var(x) var(z) (1 - corr^2).
  const double var_x = sxx / n - (sx / n) * (sx / n), var_z = szz / n - (sz / n) * (sz / n);
  if (!(var_x > 1e-6 && var_z > 1e-6) || !(std::abs(d) > 1e-9 * n * n * n * var_x * var_z)) {
    return std::nullopt;
  }
  std::array<double, 3> out{};
  for (int k = 0; k < 3; ++k) {
    double a[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a[i][j] = j == k ? r[i] : m[i][j];
    out[static_cast<std::size_t>(k)] = det(a) / d;
  }
  return out;
}

}  // namespace

CostModel::CostModel(std::vector<CostSample> finished)
    : finished_(std::move(finished)), speed_(kParticleStepsPerCoreSecond) {
  double particle_steps = 0, core_seconds = 0;
  for (const auto& run : finished_) {
    if (run.steps <= 0 || !(run.wall_s > 0)) continue;
    particle_steps += static_cast<double>(run.N) * static_cast<double>(run.steps);
    core_seconds += run.wall_s * std::max(1, run.ranks);
    ++calibration_runs_;
  }
  if (calibration_runs_ > 0 && core_seconds > 0) speed_ = particle_steps / core_seconds;

  std::map<double, std::vector<std::pair<double, double>>> same_P;
  std::vector<std::pair<double, double>> all, strains;
  std::vector<std::array<double, 3>> in_I_and_P;
  std::vector<double> steps_per_strain_unit;  // steps x I x sqrt(P) / strain, one per run
  std::vector<double> arrested_steps;
  for (const auto& run : finished_) {
    OfState& state = by_state_[{run.P, run.N}];
    if (run.status == JobStatus::arrested) {
      state.largest_arrested = std::max(state.largest_arrested, run.mu_ext);
      if (run.steps > 0) arrested_steps.push_back(double(run.steps));
    }
    if (run.status == JobStatus::done && run.I && *run.I > 0) {
      state.flowing.emplace_back(run.mu_ext, std::pow(*run.I, kSecantExponent));
    }
    if (run.status != JobStatus::done || !run.I || !(*run.I > 0) || run.steps <= 0) continue;
    const std::pair<double, double> xy{std::log(*run.I), std::log(double(run.steps))};
    all.push_back(xy);
    same_P[run.P].push_back(xy);
    if (run.P > 0) in_I_and_P.push_back({xy.first, std::log(run.P), xy.second});
    if (run.strain && *run.strain > 0 && run.P > 0) {
      strains.emplace_back(std::log(*run.I), std::log(*run.strain));
      steps_per_strain_unit.push_back(double(run.steps) * *run.I * std::sqrt(run.P) / *run.strain);
    }
  }
  for (auto& [P, state] : by_state_) std::sort(state.flowing.begin(), state.flowing.end());
  for (const auto& [P, xy] : same_P) by_pressure_[P] = {log_fit(xy), xy.front().second};
  in_I_and_P_fit_ = log_fit_in_I_and_P(in_I_and_P);
  strain_fit_ = log_fit(strains);
  if (!strains.empty()) first_ln_strain_ = strains.front().second;
  if (!steps_per_strain_unit.empty()) median_steps_per_strain_unit_ = median(steps_per_strain_unit);
  all_fit_ = log_fit(all);
  if (!all.empty()) first_ln_steps_ = all.front().second;
  if (!arrested_steps.empty()) median_arrested_steps_ = median(arrested_steps);
}

std::optional<double> CostModel::expected_I(double P, std::int64_t N, double mu_ext) const {
  static const OfState kNone;
  const auto found = by_state_.find({P, N});
  const OfState& state = found == by_state_.end() ? kNone : found->second;
  const auto& flowing = state.flowing;  // (mu_ext, I^0.45), sorted
  if (mu_ext <= state.largest_arrested) return std::nullopt;
  if (flowing.empty()) {
    // The initial guess mu_ext = 0.1 + 0.4 I_paper^0.45, inverted; I = 4 I_paper.
    if (mu_ext <= 0.1) return std::nullopt;
    return 4.0 * std::pow((mu_ext - 0.1) / 0.4, 1.0 / kSecantExponent);
  }
  if (flowing.size() == 1) {
    // Slope of the initial guess: d mu / d I_paper^0.45 = 0.4, d I^0.45 = 4^0.45 d I_paper^0.45.
    const double u =
        flowing[0].second + (mu_ext - flowing[0].first) * std::pow(4.0, kSecantExponent) / 0.4;
    return u > 0 ? std::optional<double>(std::pow(u, 1.0 / kSecantExponent)) : std::nullopt;
  }
  std::size_t hi = 1;
  while (hi + 1 < flowing.size() && flowing[hi].first < mu_ext) ++hi;
  const auto& [m0, u0] = flowing[hi - 1];
  const auto& [m1, u1] = flowing[hi];
  const double u = m1 == m0 ? u0 : u0 + (u1 - u0) * (mu_ext - m0) / (m1 - m0);
  if (!(u > 0)) return std::nullopt;
  return std::pow(u, 1.0 / kSecantExponent);
}

double CostModel::expected_steps_at_I(double P, double I, std::int64_t min_steps,
                                      std::int64_t max_steps) const {
  const auto at_P = by_pressure_.find(P);
  const bool any_at_P = at_P != by_pressure_.end();
  if (any_at_P && at_P->second.fit) {
    const LineFit& fit = *at_P->second.fit;
    return clamp_steps(std::exp(fit.first + fit.second * std::log(I)), min_steps, max_steps);
  }
  // Runs at two pressures or more: how the steps grow as P falls is measured, not assumed
  // (at I ~ 0.007 the correlation time in steps grew about as P^-1 from 1e-3 to 1e-5,
  // docs/benchmarks.md, faster than the P^-1/2 of the time scales).
  if (in_I_and_P_fit_) {
    const auto [a, b, c] = *in_I_and_P_fit_;
    return clamp_steps(std::exp(a + b * std::log(I) + c * std::log(P)), min_steps, max_steps);
  }
  // Another pressure's runs: the strain a run needs, not its steps, carries over. At fixed I
  // one unit of strain takes 1 / (I sqrt(P / rho_p) dt / dbar) steps (docs/physics.md), so
  // steps = strain(I) x K / (I sqrt(P)), K = steps I sqrt(P) / strain of the finished runs
  // (their median: the protocol's dbar sqrt(rho_p) / dt).
  if (median_steps_per_strain_unit_ && first_ln_strain_ && !any_at_P) {
    const double strain = strain_fit_
                              ? std::exp(strain_fit_->first + strain_fit_->second * std::log(I))
                              : std::exp(*first_ln_strain_);
    return clamp_steps(strain * *median_steps_per_strain_unit_ / (I * std::sqrt(P)), min_steps,
                       max_steps);
  }
  if (any_at_P) return clamp_steps(std::exp(at_P->second.first_ln_steps), min_steps, max_steps);
  if (all_fit_) {
    return clamp_steps(std::exp(all_fit_->first + all_fit_->second * std::log(I)), min_steps,
                       max_steps);
  }
  if (first_ln_steps_) return clamp_steps(std::exp(*first_ln_steps_), min_steps, max_steps);
  return static_cast<double>(max_steps);
}

double CostModel::expected_steps(double P, std::int64_t N, double mu_ext, std::int64_t min_steps,
                                 std::int64_t max_steps) const {
  if (finished_.empty()) return static_cast<double>(max_steps);
  const auto I = expected_I(P, N, mu_ext);
  if (!I) {
    return median_arrested_steps_ ? clamp_steps(*median_arrested_steps_, min_steps, max_steps)
                                  : static_cast<double>(min_steps);
  }
  return expected_steps_at_I(P, *I, min_steps, max_steps);
}

RemainingJob remaining_job(const PlannedJob& job) {
  return {job.spec.P, job.spec.N, job.spec.mu_ext, job.spec.run.min_steps, job.spec.run.max_steps};
}

RemainingJob remaining_job(const RunnablePoint& point) {
  const RunParams defaults;
  return {point.P,
          point.N,
          point.mu_ext,
          point.min_steps > 0 ? point.min_steps : defaults.min_steps,
          point.max_steps > 0 ? point.max_steps : defaults.max_steps,
          point.jobs};
}

CostEstimate estimate_remaining(const Campaign& campaign, const CostModel& model,
                                const std::vector<RemainingJob>& runnable,
                                const std::vector<PlacementRecord>& placements) {
  CostEstimate estimate;
  const double speed = model.particle_steps_per_core_second();
  // Ranks share a run's particle-steps: its core time does not depend on them.
  auto add = [&](double N, double steps, double max_steps, double runs = 1) {
    estimate.particle_steps += runs * N * steps;
    estimate.core_seconds += runs * N * steps / speed;
    estimate.upper_bound_core_seconds += runs * N * max_steps / speed;
  };
  for (const RemainingJob& job : runnable) {
    estimate.jobs += static_cast<std::size_t>(job.jobs);
    add(double(job.N), model.expected_steps(job.P, job.N, job.mu_ext, job.min_steps, job.max_steps),
        double(job.max_steps), double(job.jobs));
  }
  for (const CampaignState& state : campaign.states) {
    auto record_of = [&](const std::string& kind, double target) -> const PlacementRecord* {
      for (const auto& r : placements) {
        if (r.P == state.P && r.N == state.N && r.kind == kind && r.target == target) return &r;
      }
      return nullptr;
    };
    const double R = campaign.realizations;
    for (double target : state.I_target) {
      const PlacementRecord* record = record_of(kITargetKind, target);
      if (record && record->status != PlacementStatus::searching) continue;
      const double probes = std::max(1.0, 3.0 - (record ? record->probes : 0));
      const double runs = probes + (R - 1);
      const double I = state.I_target_paper ? 4 * target : target;
      estimate.placement_runs += runs;
      const double steps =
          model.expected_steps_at_I(state.P, I, state.run.min_steps, state.run.max_steps);
      for (int k = 0; k < static_cast<int>(runs); ++k) {
        add(double(state.N), steps, double(state.run.max_steps));
      }
    }
    if (state.arrest_boundary) {
      const PlacementRecord* record = record_of(kArrestBoundaryKind, 0);
      if (record && record->status != PlacementStatus::searching) continue;
      CampaignState boundary_only = state;
      boundary_only.I_target.clear();
      const double runs =
          std::max<double>(state.arrest_boundary->realizations,
                           expected_placement_runs(boundary_only, campaign.realizations) -
                               (record ? record->probes : 0) * state.arrest_boundary->realizations);
      estimate.placement_runs += runs;
      const double steps =
          model.expected_steps(state.P, state.N, peyneau_roux_mu_c(double(state.N)),
                               state.run.min_steps, state.run.max_steps);
      for (int k = 0; k < static_cast<int>(runs); ++k) {
        add(double(state.N), steps, double(state.run.max_steps));
      }
    }
  }
  return estimate;
}

std::string format_core_time(double core_seconds) {
  char text[48];
  const double hours = core_seconds / 3600.0;
  if (hours >= 1.0) {
    std::snprintf(text, sizeof text, "%.1f core-hours", hours);
  } else if (core_seconds < 60.0) {
    std::snprintf(text, sizeof text, "%.0f core-seconds", core_seconds);
  } else {
    std::snprintf(text, sizeof text, "%.1f core-minutes", core_seconds / 60.0);
  }
  return text;
}

}  // namespace rheo

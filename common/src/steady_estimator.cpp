#include "rheo/steady_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "rheo/series_format.hpp"
#include "rheo/steady_state.hpp"

namespace rheo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Per-sample vector y_k: rates and instantaneous values, weighted by the interval dt_k.
constexpr std::size_t kL = 0;      // 9 entries, row-major L
constexpr std::size_t kSigma = 9;  // xx yy zz xy xz yz
constexpr std::size_t kPhi = 15;
constexpr std::size_t kZ = 16;
constexpr std::size_t kKe = 17;
constexpr std::size_t kLx = 18;      // lx ly lz
constexpr std::size_t kFabric = 21;  // xx yy zz xy xz yz
constexpr std::size_t kWidth = 27;
using Vector = std::array<double, kWidth>;

// Groups of y that share one scale for the directional difference.
struct Group {
  std::size_t first, count;
};
constexpr std::array<Group, 9> kGroups{{{kL, 9},
                                        {kSigma, 6},
                                        {kPhi, 1},
                                        {kZ, 1},
                                        {kKe, 1},
                                        {kLx, 1},
                                        {kLx + 1, 1},
                                        {kLx + 2, 1},
                                        {kFabric, 6}}};

constexpr std::size_t kOutputs = kStatObservables.size();
using Outputs = std::array<double, kOutputs>;

constexpr std::size_t output_index(std::string_view name) {
  for (std::size_t i = 0; i < kStatObservables.size(); ++i) {
    if (kStatObservables[i] == name) return i;
  }
  return kStatObservables.size();
}

MeanState mean_state_of(const Vector& y) {
  MeanState m;
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) m.L[i][j] = y[kL + 3 * i + j];
  }
  const double* s = &y[kSigma];
  m.sigma = Mat3{{{s[0], s[3], s[4]}, {s[3], s[1], s[5]}, {s[4], s[5], s[2]}}};
  m.phi = y[kPhi];
  m.Z = y[kZ];
  m.ke = y[kKe];
  m.lx = y[kLx];
  m.ly = y[kLx + 1];
  m.lz = y[kLx + 2];
  for (std::size_t i = 0; i < 6; ++i) m.fabric[i] = y[kFabric + i];
  return m;
}

Mat3 fabric_matrix(const std::array<double, 6>& f) {
  return Mat3{{{f[0], f[3], f[4]}, {f[3], f[1], f[5]}, {f[4], f[5], f[2]}}};
}

/// Deviatoric rates of L: D' in place of D, g = sqrt(2 D':D').
RateDecomposition deviatoric_rates(const Mat3& L) {
  RateDecomposition r = decompose(L);
  r.D = deviator(r.D);
  r.g = std::sqrt(2 * contract(r.D, r.D));
  r.gdot = r.g / 2;
  return r;
}

Outputs outputs_of(const MeanState& m, double mean_diameter, double rho_p) {
  const RateDecomposition rates = deviatoric_rates(m.L);
  const FlowObservables flow = flow_observables(m.sigma, rates, mean_diameter, rho_p);
  const double trD = trace(m.L);
  Outputs out{};
  auto set = [&out](std::string_view name, double v) { out[output_index(name)] = v; };
  visit_flow_values(rates, flow, set);
  set("phi", m.phi);
  set("Z", m.Z);
  set("a_c", fabric_anisotropy(fabric_matrix(m.fabric)));
  set("ke", m.ke);
  set("lx", m.lx);
  set("ly", m.ly);
  set("lz", m.lz);
  set("D_trace", trD);
  set("trD_g", rates.g > 0 ? trD / rates.g : kNaN);
  return out;
}

/// Walks SOURCE, undoing flips, and calls VISIT(y_k, dt_k, raw sample) for every interval.
template <class Visit>
std::int64_t walk(const FlowSampleSource& source, Visit&& visit) {
  bool first = true;
  Cell unwrapped;
  double time = 0;
  std::int64_t intervals = 0;
  source([&](const FlowSample& s) {
    if (first) {
      unwrapped = s.cell;
      time = s.time;
      first = false;
      return;
    }
    const double dt = s.time - time;
    const Cell next = unwrap_cell(unwrapped, s.cell);
    Vector y{};
    if (dt > 0) {
      const Mat3 L = velocity_gradient(unwrapped, next, dt);
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = 0; j < 3; ++j) y[kL + 3 * i + j] = L[i][j];
      }
    }
    y[kSigma + 0] = s.sigma[0][0];
    y[kSigma + 1] = s.sigma[1][1];
    y[kSigma + 2] = s.sigma[2][2];
    y[kSigma + 3] = s.sigma[0][1];
    y[kSigma + 4] = s.sigma[0][2];
    y[kSigma + 5] = s.sigma[1][2];
    y[kPhi] = s.phi;
    y[kZ] = s.Z;
    y[kKe] = s.ke;
    y[kLx] = s.cell.lx;
    y[kLx + 1] = s.cell.ly;
    y[kLx + 2] = s.cell.lz;
    for (std::size_t i = 0; i < 6; ++i) y[kFabric + i] = s.fabric[i];
    unwrapped = next;
    time = s.time;
    if (dt > 0) {
      visit(y, dt, s);
      ++intervals;
    }
  });
  return intervals;
}

/// Weighted sums of y over consecutive samples.
struct Sums {
  Vector s{};
  double t = 0;
  void add(const Vector& y, double dt) {
    for (std::size_t i = 0; i < kWidth; ++i) s[i] += y[i] * dt;
    t += dt;
  }
  void add(const Sums& o) {
    for (std::size_t i = 0; i < kWidth; ++i) s[i] += o.s[i];
    t += o.t;
  }
  void subtract(const Sums& o) {
    for (std::size_t i = 0; i < kWidth; ++i) s[i] -= o.s[i];
    t -= o.t;
  }
  Vector mean() const {
    Vector m{};
    for (std::size_t i = 0; i < kWidth; ++i) m[i] = t > 0 ? s[i] / t : kNaN;
    return m;
  }
};

/// Fixed-memory bins of sums: at most CAPACITY bins of 2^k consecutive intervals each.
class SumBins {
 public:
  void add(const Vector& y, double dt) {
    partial_.add(y, dt);
    if (++partial_n_ < width_) return;
    bins_.push_back(partial_);
    partial_ = Sums{};
    partial_n_ = 0;
    if (bins_.size() == kCapacity) {
      for (std::size_t i = 0; i < kCapacity / 2; ++i) {
        bins_[i] = bins_[2 * i];
        bins_[i].add(bins_[2 * i + 1]);
      }
      bins_.resize(kCapacity / 2);
      width_ *= 2;
    }
  }
  /// Completed bins plus the partial one (if any).
  std::vector<Sums> all() const {
    std::vector<Sums> out = bins_;
    if (partial_n_ > 0) out.push_back(partial_);
    return out;
  }

 private:
  static constexpr std::size_t kCapacity = 1024;
  std::vector<Sums> bins_;
  Sums partial_;
  std::int64_t partial_n_ = 0;
  std::int64_t width_ = 1;
};

struct Blocking {
  double error = kNaN;  ///< standard error of the mean at the chosen level
  bool found = false;   ///< the optimal-block rule was met
};

/// Flyvbjerg-Petersen blocking with the optimal-block rule of Lee, Drummond and Needs (2011):
/// the smallest block size B = 2^k with B^3 > 2 n (e_k / e_0)^4 (and >= 4 blocks). Without one,
/// the largest error among levels with >= 4 blocks (a lower bound).
Blocking optimal_blocking(const BlockAverager& blocks) {
  const auto levels = blocks.levels();
  Blocking out;
  if (levels.empty()) return out;
  const double n = static_cast<double>(blocks.count());
  const double e0 = levels.front().error;
  double largest = 0;
  for (const auto& level : levels) {
    if (level.blocks < 4) break;
    largest = std::max(largest, level.error);
    if (!(e0 > 0)) {
      out.error = 0;
      out.found = true;
      return out;
    }
    const double block = std::ldexp(1.0, level.level);
    const double ratio = level.error / e0;
    if (block * block * block > 2 * n * ratio * ratio * ratio * ratio) {
      out.error = level.error;
      out.found = true;
      return out;
    }
  }
  out.error = largest > 0 ? largest : e0;
  return out;
}

struct Jackknife {
  Outputs value{}, err{};
};

/// Jackknife over GROUPS (each a Sums): leave one group out, recompute, combine.
Jackknife jackknife(const std::vector<Sums>& groups, double mean_diameter, double rho_p) {
  Jackknife out;
  Sums total;
  for (const auto& g : groups) total.add(g);
  out.value = outputs_of(mean_state_of(total.mean()), mean_diameter, rho_p);
  const std::size_t B = groups.size();
  if (B < 2) {
    out.err.fill(kNaN);
    return out;
  }
  std::vector<Outputs> leave(B);
  for (std::size_t b = 0; b < B; ++b) {
    Sums rest = total;
    rest.subtract(groups[b]);
    leave[b] = outputs_of(mean_state_of(rest.mean()), mean_diameter, rho_p);
  }
  for (std::size_t o = 0; o < kOutputs; ++o) {
    double mean = 0;
    for (const auto& l : leave) mean += l[o];
    mean /= static_cast<double>(B);
    double ss = 0;
    for (const auto& l : leave) ss += (l[o] - mean) * (l[o] - mean);
    out.err[o] = std::sqrt(static_cast<double>(B - 1) / static_cast<double>(B) * ss);
  }
  return out;
}

/// Groups BINS into COUNT contiguous groups of as equal a size as the bins allow.
std::vector<Sums> group_bins(const std::vector<Sums>& bins, std::size_t first, std::size_t last,
                             std::size_t count) {
  std::vector<Sums> groups(count);
  const std::size_t n = last - first;
  for (std::size_t g = 0; g < count; ++g) {
    const std::size_t from = first + g * n / count, to = first + (g + 1) * n / count;
    for (std::size_t i = from; i < to; ++i) groups[g].add(bins[i]);
  }
  return groups;
}

}  // namespace

std::map<std::string, double> headline_values(const MeanState& mean, double mean_diameter,
                                              double rho_p) {
  const Outputs out = outputs_of(mean, mean_diameter, rho_p);
  std::map<std::string, double> values;
  for (std::size_t i = 0; i < kOutputs; ++i) values[std::string(kStatObservables[i])] = out[i];
  return values;
}

EstimatorResult estimate_steady_window(const FlowSampleSource& source,
                                       const EstimatorSettings& settings) {
  const double d = settings.mean_diameter, rho = settings.rho_p;
  EstimatorResult result;

  // Pass 1: sums and fixed-memory bins of sums.
  Sums total;
  SumBins bins;
  const std::int64_t n = walk(source, [&](const Vector& y, double dt, const FlowSample&) {
    total.add(y, dt);
    bins.add(y, dt);
  });
  result.intervals = n;
  const Vector mean = total.mean();
  const MeanState mean_state = mean_state_of(mean);
  const Outputs headline = outputs_of(mean_state, d, rho);
  result.mean_L = mean_state.L;
  result.mean_sigma = mean_state.sigma;
  result.duration = total.t;
  result.shear_rate_window = n > 0 ? total.t / static_cast<double>(n) : kNaN;
  const std::size_t g_index = output_index("shear_rate");
  result.strain = headline[g_index] * total.t;
  if (n < 2) {
    for (std::size_t o = 0; o < kOutputs; ++o) {
      Estimate e;
      e.value = n > 0 ? headline[o] : kNaN;
      e.err = e.var = e.n_eff = e.tau_int = kNaN;
      e.n = n;
      result.estimates[std::string(kStatObservables[o])] = e;
    }
    return result;
  }

  // Pass 2: linearised series (FP blocking) and per-sample fluctuations.
  const RateDecomposition rates = deviatoric_rates(mean_state.L);
  const double g = rates.g, gdot = rates.gdot, P = headline[output_index("pressure")];
  const Mat3 commutator = subtract(matmul(rates.D, rates.W), matmul(rates.W, rates.D));
  const Mat3 D2_dev = deviator(matmul(rates.D, rates.D));
  std::array<double, kGroups.size()> group_scale{};
  for (std::size_t k = 0; k < kGroups.size(); ++k) {
    double s = 0;
    for (std::size_t i = 0; i < kGroups[k].count; ++i) {
      s += mean[kGroups[k].first + i] * mean[kGroups[k].first + i];
    }
    group_scale[k] = std::sqrt(s);
  }
  std::vector<BlockAverager> linearised(kOutputs);
  std::vector<RunningMoments> fluctuation(kOutputs);
  const double root = std::sqrt(rho / P);
  walk(source, [&](const Vector& y, double, const FlowSample& s) {
    Vector dir{};
    for (std::size_t i = 0; i < kWidth; ++i) dir[i] = y[i] - mean[i];
    double ratio = 0;
    for (std::size_t k = 0; k < kGroups.size(); ++k) {
      double norm2 = 0;
      for (std::size_t i = 0; i < kGroups[k].count; ++i) {
        norm2 += dir[kGroups[k].first + i] * dir[kGroups[k].first + i];
      }
      if (norm2 > 0)
        ratio = std::max(ratio, group_scale[k] > 0 ? std::sqrt(norm2) / group_scale[k] : 1.0);
    }
    if (ratio > 0 && std::isfinite(ratio)) {
      const double eps = std::min(1.0, 1e-6 / ratio);
      Vector plus = mean, minus = mean;
      for (std::size_t i = 0; i < kWidth; ++i) {
        plus[i] += eps * dir[i];
        minus[i] -= eps * dir[i];
      }
      const Outputs up = outputs_of(mean_state_of(plus), d, rho);
      const Outputs down = outputs_of(mean_state_of(minus), d, rho);
      for (std::size_t o = 0; o < kOutputs; ++o) linearised[o].add((up[o] - down[o]) / (2 * eps));
    } else {
      for (std::size_t o = 0; o < kOutputs; ++o) linearised[o].add(0.0);
    }
    // Fluctuations on the fixed mean-flow tensors.
    Mat3 L{};
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < 3; ++j) L[i][j] = y[kL + 3 * i + j];
    }
    const Mat3 D = scale(add(L, transpose(L)), 0.5);
    const double g_k = g > 0 ? 2 * contract(D, rates.D) / g : kNaN;
    const double tau_k = g > 0 ? contract(s.sigma, rates.D) / g : kNaN;
    const double N1_k = gdot > 0 ? contract(s.sigma, commutator) / (2 * gdot * gdot) : kNaN;
    const double N0_k = gdot > 0 ? -3 / (2 * gdot * gdot) * contract(s.sigma, D2_dev) : kNaN;
    auto add = [&fluctuation](std::string_view name, double v) {
      fluctuation[output_index(name)].add(v);
    };
    add("shear_rate", g_k);
    add("gdot_paper", g_k / 2);
    add("I", g_k * d * root);
    add("I_paper", g_k / 2 * (d / 2) * root);
    add("tau", tau_k);
    add("N1", N1_k);
    add("N0", N0_k);
    add("mu", tau_k / P);
    add("N1_P", N1_k / P);
    add("N0_P", N0_k / P);
    add("pressure", -trace(s.sigma) / 3);
    add("phi", s.phi);
    add("Z", s.Z);
    add("ke", s.ke);
    add("lx", s.cell.lx);
    add("ly", s.cell.ly);
    add("lz", s.cell.lz);
    add("D_trace", trace(L));
    add("a_c", fabric_anisotropy(fabric_matrix(s.fabric)));
  });

  // Correlation times and the block length.
  std::array<double, kOutputs> tau{};
  std::array<bool, kOutputs> plateau{};
  const double nd = static_cast<double>(n);
  for (std::size_t o = 0; o < kOutputs; ++o) {
    const double var_u = linearised[o].variance();
    // Fluctuations at the level of rounding (a constant observable) count as none.
    if (!(std::sqrt(var_u) > 1e-9 * std::fabs(headline[o]))) {
      plateau[o] = true;
      tau[o] = 0.5;
      continue;
    }
    const Blocking b = optimal_blocking(linearised[o]);
    plateau[o] = b.found;
    tau[o] = std::max(0.5, nd * b.error * b.error / (2 * var_u));
  }
  bool key_plateaus = true;
  double tau_max = 0.5;
  std::vector<std::string> gating = settings.gating;
  if (gating.empty()) gating.assign(kKeyObservables.begin(), kKeyObservables.end());
  for (const auto& name : gating) {
    const std::size_t o = output_index(name);
    if (o >= kOutputs) continue;
    tau_max = std::max(tau_max, tau[o]);
    key_plateaus = key_plateaus && plateau[o];
    if (!result.gating.empty()) result.gating += ", ";
    result.gating += name;
  }
  result.tau_int_max = tau_max;
  const double block_length = std::max(1.0, settings.block_tau * tau_max);
  const auto decorrelated_blocks = static_cast<std::int64_t>(nd / block_length);
  const std::vector<Sums> all_bins = bins.all();
  auto even = [](std::int64_t v) { return v - v % 2; };
  std::int64_t B =
      std::clamp<std::int64_t>(decorrelated_blocks, settings.min_blocks, settings.max_blocks);
  B = std::min<std::int64_t>(even(B), even(static_cast<std::int64_t>(all_bins.size())));
  result.decorrelated =
      key_plateaus && decorrelated_blocks >= settings.min_blocks && B >= settings.min_blocks;
  result.decorrelated_blocks = nd / block_length;
  result.required_blocks = settings.min_blocks;
  result.key_plateaus = key_plateaus;
  if (B < 2) {
    for (std::size_t o = 0; o < kOutputs; ++o) {
      Estimate e;
      e.value = headline[o];
      e.err = e.n_eff = kNaN;
      e.var = fluctuation[o].count() > 0 ? fluctuation[o].variance() : linearised[o].variance();
      e.n = n;
      e.tau_int = tau[o];
      e.plateau = plateau[o];
      result.estimates[std::string(kStatObservables[o])] = e;
    }
    return result;
  }
  const auto blocks = static_cast<std::size_t>(B);
  result.blocks = static_cast<int>(B);
  result.block_samples = nd / static_cast<double>(B);

  const Jackknife whole = jackknife(group_bins(all_bins, 0, all_bins.size(), blocks), d, rho);
  // Halves: the first and the second half of the bins, each with B/2 jackknife blocks.
  const std::size_t middle = all_bins.size() / 2;
  const Jackknife first = jackknife(group_bins(all_bins, 0, middle, blocks / 2), d, rho);
  const Jackknife second =
      jackknife(group_bins(all_bins, middle, all_bins.size(), blocks / 2), d, rho);
  for (std::size_t o = 0; o < kOutputs; ++o) {
    const std::string name(kStatObservables[o]);
    Estimate e;
    e.value = headline[o];
    e.err = whole.err[o];
    e.var = fluctuation[o].count() > 0 ? fluctuation[o].variance() : linearised[o].variance();
    e.n = n;
    const double var_u = linearised[o].variance();
    e.n_eff = e.err > 0 ? var_u / (e.err * e.err) : kNaN;
    e.tau_int = tau[o];
    e.plateau = plateau[o];
    result.estimates[name] = e;
    Estimate h1, h2;
    h1.value = first.value[o];
    h1.err = first.err[o];
    h2.value = second.value[o];
    h2.err = second.err[o];
    result.first_half[name] = h1;
    result.second_half[name] = h2;
  }
  return result;
}

PrecisionVerdict judge_precision(const EstimatorResult& result, const PrecisionTargets& targets) {
  PrecisionVerdict verdict;
  auto estimate = [&result](const char* name) -> const Estimate* {
    const auto it = result.estimates.find(name);
    return it == result.estimates.end() ? nullptr : &it->second;
  };
  char text[256];
  std::string unmet;
  auto note = [&unmet](const std::string& s) {
    if (!unmet.empty()) unmet += "; ";
    unmet += s;
  };
  auto relative = [&](const char* name, double target) {
    if (!(target > 0)) return;
    const Estimate* e = estimate(name);
    const double rel = e != nullptr ? e->err / std::fabs(e->value) : kNaN;
    if (!(rel <= target)) {
      std::snprintf(text, sizeof text, "relative error of %s %.3g > %.3g", name, rel, target);
      note(text);
    }
  };
  relative("mu", targets.mu_rel_err);
  relative("I", targets.I_rel_err);
  if (targets.phi_err > 0) {
    const Estimate* e = estimate("phi");
    const double err = e != nullptr ? e->err : kNaN;
    if (!(err <= targets.phi_err)) {
      std::snprintf(text, sizeof text, "error of phi %.3g > %.3g", err, targets.phi_err);
      note(text);
    }
  }
  if (!result.key_plateaus) {
    note("the blocking of " + result.gating +
         " found no optimal block yet (too few samples for "
         "their correlation time)");
  } else if (!result.decorrelated) {
    std::snprintf(text, sizeof text,
                  "%lld samples hold %.1f decorrelated blocks (correlation time %.4g samples); "
                  "%d are needed",
                  static_cast<long long>(result.intervals), result.decorrelated_blocks,
                  result.tau_int_max, result.required_blocks);
    note(text);
  }
  verdict.targets_met = unmet.empty();
  verdict.unmet = unmet;

  std::string why;
  auto why_note = [&why](const std::string& s) {
    if (!why.empty()) why += "; ";
    why += s;
  };
  const double z = targets.stationarity_z;
  if (const Estimate* e = estimate("trD_g"); e != nullptr) {
    if (!(std::fabs(e->value) <= z * e->err)) {
      std::snprintf(text, sizeof text, "tr(D)/g = %.3g +- %.2g: the packing %s", e->value, e->err,
                    e->value < 0 ? "compacts" : "dilates");
      why_note(text);
    }
  }
  for (const char* name : {"mu", "phi", "I"}) {
    const auto a = result.first_half.find(name), b = result.second_half.find(name);
    if (a == result.first_half.end() || b == result.second_half.end()) {
      why_note(std::string("no halves for ") + name);
      continue;
    }
    const double diff = b->second.value - a->second.value;
    const double err = std::hypot(a->second.err, b->second.err);
    if (!(std::fabs(diff) <= z * err)) {
      std::snprintf(text, sizeof text, "%s moved from %.5g to %.5g between the halves (+- %.2g)",
                    name, a->second.value, b->second.value, err);
      why_note(text);
    }
  }
  verdict.stationary = why.empty();
  verdict.not_stationary = why;
  return verdict;
}

}  // namespace rheo

namespace rheo {

EstimatorSettings estimator_settings(const PrecisionTargets& targets, double mean_diameter,
                                     double rho_p) {
  EstimatorSettings s;
  s.mean_diameter = mean_diameter;
  s.rho_p = rho_p;
  s.min_blocks = targets.min_blocks;
  s.max_blocks = std::max(32, targets.min_blocks);
  s.block_tau = targets.block_tau;
  if (targets.mu_rel_err > 0) s.gating.emplace_back("mu");
  if (targets.phi_err > 0) s.gating.emplace_back("phi");
  if (targets.I_rel_err > 0) s.gating.emplace_back("I");
  return s;
}

}  // namespace rheo

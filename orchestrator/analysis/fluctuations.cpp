// Fluctuation scaling (the paper's table of exponents), agreement tests of per-state fit
// parameters, and the inertial-number convention.
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "rheo/analysis.hpp"

namespace rheo {

std::string to_string(IConvention convention) {
  return convention == IConvention::paper ? "paper" : "standard";
}

IConvention parse_i_convention(const std::string& name) {
  if (name == "paper") return IConvention::paper;
  if (name == "standard") return IConvention::standard;
  throw std::invalid_argument("unknown inertial-number convention \"" + name +
                              "\" (expected paper or standard)");
}

std::string i_column(IConvention convention) {
  return convention == IConvention::paper ? "I_paper" : "I";
}

AgreementTest test_agreement(const std::vector<double>& values, const std::vector<double>& errors,
                             double p_threshold) {
  AgreementTest t;
  double sw = 0, swv = 0;
  std::vector<std::pair<double, double>> used;
  for (std::size_t i = 0; i < values.size() && i < errors.size(); ++i) {
    if (!std::isfinite(values[i]) || !std::isfinite(errors[i]) || !(errors[i] > 0)) continue;
    used.emplace_back(values[i], errors[i]);
    const double w = 1 / (errors[i] * errors[i]);
    sw += w;
    swv += w * values[i];
  }
  t.n = static_cast<int>(used.size());
  if (t.n < 2) {
    t.mean = t.mean_err = t.chi2 = t.p_value = std::numeric_limits<double>::quiet_NaN();
    t.message = "agreement test: " + std::to_string(t.n) +
                " value(s) with a finite error > 0, need at least 2";
    return t;
  }
  t.mean = swv / sw;
  t.mean_err = std::sqrt(1 / sw);
  for (const auto& [v, e] : used) t.chi2 += (v - t.mean) * (v - t.mean) / (e * e);
  t.dof = t.n - 1;
  t.p_value = gsl_cdf_chisq_Q(t.chi2, t.dof);
  t.agree = t.p_value >= p_threshold;
  t.ok = true;
  char buf[160];
  std::snprintf(buf, sizeof buf, "chi2 = %.3g for %d dof, p = %.3g: %s within errors", t.chi2,
                t.dof, t.p_value, t.agree ? "agree" : "do not agree");
  t.message = buf;
  return t;
}

const std::vector<ScalingExponents>& paper_scaling_exponents() {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  // Santos et al., table of fluctuation exponents (variance Delta): a, b, c, d, e, d+, e+.
  static const std::vector<ScalingExponents> table{
      {"pressure", "P", 0.5, -0.73, 0, 0.686, 0.003, 0.387, nan, nan, nan},
      {"shear_rate", "shear rate", 0.5, -1, -0.5, 0.54, 0.01, 0.73, nan, nan, nan},
      {"a_c", "a_c", 0.5, 0, -0.5, 0.20, 0.02, -0.1, 0.880, 0.008, -0.88},
      {"tau", "tau", 0.5, -1, -0.5, -0.8, 0.2, 1.8, 0.519, 0.005, 0.481},
      {"N1", "N_1", 0.5, -1, -0.5, -0.28, 0.08, 1.28, 0.367, 0.003, 0.633},
      {"N0", "N_0", 0.5, -0.5, -0.5, -0.5, 0.1, 1.5, 0.369, 0.003, 0.61},
      {"phi", "phi", 0.5, 0, 0, 0.12, 0.02, -0.06, 0.58, 0.07, -0.29},
      {"Z", "Z", 0.5, 0, 0, -0.28, 0.01, 0.14, nan, nan, nan},
  };
  return table;
}

double scaled_x(const FluctuationPoint& p, const ScalingExponents& e) {
  return std::pow(p.P, e.c) * p.I;
}

double scaled_y(const FluctuationPoint& p, const ScalingExponents& e) {
  return std::pow(static_cast<double>(p.N), e.a) * std::pow(p.P, e.b) * p.delta;
}

namespace {

FluctuationFit fit_range(const std::vector<FluctuationPoint>& points, const ScalingExponents& ex,
                         const FluctuationOptions& options, const std::string& range, double lo,
                         double hi) {
  FluctuationFit fit;
  fit.property = ex.property;
  fit.range = range;
  fit.a = ex.a;
  fit.b = ex.b;
  fit.c = ex.c;
  fit.I_lo = lo;
  fit.I_hi = hi;
  std::vector<double> x, y;
  for (const auto& p : points) {
    if (!p.usable && !options.include_unusable) continue;
    if (!(std::isfinite(p.I) && p.I > 0 && std::isfinite(p.delta) && p.delta > 0 &&
          std::isfinite(p.P) && p.P > 0 && p.N > 0))
      continue;
    if (!(p.I >= lo && p.I < hi)) continue;
    x.push_back(std::log10(scaled_x(p, ex)));
    y.push_back(std::log10(scaled_y(p, ex)));
  }
  fit.n = static_cast<int>(x.size());
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  fit.d = fit.d_err = fit.log10_K = fit.log10_K_err = fit.e = fit.e_err = fit.r2 = nan;
  if (fit.n < 3) {
    fit.message = "too few points: " + std::to_string(fit.n) + ", need at least 3";
    return fit;
  }
  double xmin = x[0], xmax = x[0];
  for (double v : x) {
    xmin = std::min(xmin, v);
    xmax = std::max(xmax, v);
  }
  if (!(xmax - xmin > 1e-12)) {
    fit.message = "P^c I does not vary over the points";
    return fit;
  }
  double c0 = 0, c1 = 0, cov00 = 0, cov01 = 0, cov11 = 0, sumsq = 0;
  gsl_set_error_handler_off();
  if (gsl_fit_linear(x.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11,
                     &sumsq) != GSL_SUCCESS) {
    fit.message = "linear regression failed";
    return fit;
  }
  double ybar = 0;
  for (double v : y) ybar += v;
  ybar /= static_cast<double>(y.size());
  double sstot = 0;
  for (double v : y) sstot += (v - ybar) * (v - ybar);
  fit.d = c1;
  fit.d_err = std::sqrt(cov11);
  fit.log10_K = c0;
  fit.log10_K_err = std::sqrt(cov00);
  fit.e = fit.d * (ex.c - 0.5) - ex.b;
  fit.e_err = std::abs(ex.c - 0.5) * fit.d_err;
  fit.r2 = sstot > 0 ? 1 - sumsq / sstot : 1.0;
  fit.ok = std::isfinite(fit.d) && std::isfinite(fit.d_err);
  if (!fit.ok) fit.message = "result is not finite";
  return fit;
}

}  // namespace

std::vector<FluctuationFit> fit_fluctuation(const std::vector<FluctuationPoint>& points,
                                            const ScalingExponents& exponents,
                                            const FluctuationOptions& options) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (options.split_I && !(std::isfinite(*options.split_I) && *options.split_I > 0))
    throw std::invalid_argument("fluctuation fit: the split I must be finite and > 0");
  std::vector<FluctuationFit> out;
  out.push_back(fit_range(points, exponents, options, "all", 0.0, inf));
  if (options.split_I) {
    out.push_back(fit_range(points, exponents, options, "low", 0.0, *options.split_I));
    out.push_back(fit_range(points, exponents, options, "high", *options.split_I, inf));
  }
  return out;
}

}  // namespace rheo

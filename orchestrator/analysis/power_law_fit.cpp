// fit_power_law: y = c + s A x^alpha. A profile scan of alpha (linear in c, A for fixed alpha)
// gives a global starting point; GSL's gsl_multifit_nlinear (trust-region Levenberg-Marquardt)
// then minimises chi2 on all parameters and gives the covariance (J^T W J)^-1.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "rheo/analysis.hpp"

namespace rheo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kScanPoints = 291;  // step 0.005 on [0.05, 1.5]

struct Problem {
  const std::vector<double>& x;
  const std::vector<double>& y;
  std::vector<double> w;  // 1/y_err^2, or all 1
  double s;               // +1 or -1
};

struct LinearSolution {
  double c = kNaN, A = kNaN, chi2 = std::numeric_limits<double>::infinity();
  bool ok = false;
};

double chi2_at(const Problem& p, double c, double A, double alpha) {
  double chi2 = 0;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const double r = p.y[i] - c - p.s * A * std::pow(p.x[i], alpha);
    chi2 += p.w[i] * r * r;
  }
  return chi2;
}

// Weighted least squares of y = c + A t with t = s x^alpha, in centred form for stability.
LinearSolution solve_linear(const Problem& p, double alpha) {
  const std::size_t n = p.x.size();
  std::vector<double> t(n);
  double sw = 0, st = 0, sy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = p.s * std::pow(p.x[i], alpha);
    sw += p.w[i];
    st += p.w[i] * t[i];
    sy += p.w[i] * p.y[i];
  }
  const double tbar = st / sw, ybar = sy / sw;
  double stt = 0, sty = 0, scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dt = t[i] - tbar;
    stt += p.w[i] * dt * dt;
    sty += p.w[i] * dt * (p.y[i] - ybar);
    scale += p.w[i] * t[i] * t[i];
  }
  LinearSolution sol;
  if (!(stt > 1e-24 * scale) || !std::isfinite(stt)) return sol;
  sol.A = sty / stt;
  sol.c = ybar - sol.A * tbar;
  sol.chi2 = chi2_at(p, sol.c, sol.A, alpha);
  sol.ok = std::isfinite(sol.chi2);
  return sol;
}

double profile_chi2(const Problem& p, double alpha) {
  return solve_linear(p, alpha).chi2;
}

// Minimises the profiled chi2 on [lo, hi] by golden section.
double golden_section(const Problem& p, double lo, double hi) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  double a = lo, b = hi;
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = profile_chi2(p, x1), f2 = profile_chi2(p, x2);
  for (int it = 0; it < 200 && (b - a) > 1e-15 * (1 + std::abs(a)); ++it) {
    if (f1 <= f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = profile_chi2(p, x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = profile_chi2(p, x2);
    }
  }
  return f1 <= f2 ? x1 : x2;
}

// --- GSL nonlinear least squares (gsl_multifit_nlinear, Levenberg-Marquardt) ---------------

struct GslData {
  const Problem* p;
  double alpha_fixed;  // used when the exponent is not a parameter
  bool free_alpha;
};

// Residuals (unweighted; GSL applies the weights): f_i = c + s A x_i^alpha - y_i.
int gsl_residuals(const gsl_vector* params, void* data, gsl_vector* f) {
  const auto& d = *static_cast<const GslData*>(data);
  const double c = gsl_vector_get(params, 0), A = gsl_vector_get(params, 1);
  const double alpha = d.free_alpha ? gsl_vector_get(params, 2) : d.alpha_fixed;
  for (std::size_t i = 0; i < d.p->x.size(); ++i)
    gsl_vector_set(f, i, c + d.p->s * A * std::pow(d.p->x[i], alpha) - d.p->y[i]);
  return GSL_SUCCESS;
}

int gsl_jacobian(const gsl_vector* params, void* data, gsl_matrix* J) {
  const auto& d = *static_cast<const GslData*>(data);
  const double A = gsl_vector_get(params, 1);
  const double alpha = d.free_alpha ? gsl_vector_get(params, 2) : d.alpha_fixed;
  for (std::size_t i = 0; i < d.p->x.size(); ++i) {
    const double xa = std::pow(d.p->x[i], alpha);
    gsl_matrix_set(J, i, 0, 1.0);
    gsl_matrix_set(J, i, 1, d.p->s * xa);
    if (d.free_alpha) gsl_matrix_set(J, i, 2, d.p->s * A * xa * std::log(d.p->x[i]));
  }
  return GSL_SUCCESS;
}

struct GslResult {
  double c = kNaN, A = kNaN, alpha = kNaN;
  std::array<double, 3> variance{kNaN, kNaN, kNaN};  // diagonal of (J^T W J)^-1
  bool converged = false;
  bool singular = false;
};

// Minimises chi2 from (c, A, alpha) with GSL's trust-region Levenberg-Marquardt solver and
// returns the optimum with the covariance (J^T W J)^-1 (unscaled). With free_alpha false the
// exponent stays at ALPHA. With iterate false only the covariance at the start is computed.
GslResult gsl_fit(const Problem& p, double c, double A, double alpha, bool free_alpha,
                  bool iterate = true) {
  const std::size_t n = p.x.size(), k = free_alpha ? 3 : 2;
  GslData data{&p, alpha, free_alpha};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = gsl_residuals;
  fdf.df = gsl_jacobian;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = k;
  fdf.params = &data;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  params.trs = gsl_multifit_nlinear_trs_lm;
  params.scale = gsl_multifit_nlinear_scale_more;
  gsl_multifit_nlinear_workspace* work =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, k);
  gsl_vector* x0 = gsl_vector_alloc(k);
  gsl_vector* w = gsl_vector_alloc(n);
  gsl_matrix* covar = gsl_matrix_alloc(k, k);
  gsl_vector_set(x0, 0, c);
  gsl_vector_set(x0, 1, A);
  if (free_alpha) gsl_vector_set(x0, 2, alpha);
  for (std::size_t i = 0; i < n; ++i) gsl_vector_set(w, i, p.w[i]);

  GslResult out;
  int info = 0;
  gsl_multifit_nlinear_winit(x0, w, &fdf, work);
  const int status =
      iterate ? gsl_multifit_nlinear_driver(200, 1e-12, 1e-12, 0.0, nullptr, nullptr, &info, work)
              : GSL_SUCCESS;
  const gsl_vector* best = gsl_multifit_nlinear_position(work);
  out.c = gsl_vector_get(best, 0);
  out.A = gsl_vector_get(best, 1);
  out.alpha = free_alpha ? gsl_vector_get(best, 2) : alpha;
  out.converged = status == GSL_SUCCESS || status == GSL_EMAXITER;
  // Columns of J with |R_ii| <= 1e-12 |R_11| are dropped (zero rows/columns): singular.
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(work), 1e-12, covar);
  for (std::size_t a = 0; a < k; ++a) {
    out.variance[a] = gsl_matrix_get(covar, a, a);
    if (!(out.variance[a] > 0)) out.singular = true;
  }
  if (!free_alpha) out.variance[2] = 0.0;
  gsl_matrix_free(covar);
  gsl_vector_free(w);
  gsl_vector_free(x0);
  gsl_multifit_nlinear_free(work);
  return out;
}

PowerLawFit failure(PowerLawFit fit, std::string message) {
  fit.c = fit.A = fit.alpha = fit.c_err = fit.A_err = fit.alpha_err = kNaN;
  fit.r2 = fit.chi2_per_dof = kNaN;
  fit.ok = false;
  fit.message = std::move(message);
  return fit;
}

std::string describe_index(const char* what, std::size_t i, double value) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s[%zu] = %g", what, i, value);
  return buf;
}

std::size_t count_distinct(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return static_cast<std::size_t>(std::unique(values.begin(), values.end()) - values.begin());
}

}  // namespace

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& y_err, Sign sign,
                          std::optional<double> fixed_alpha) {
  // GSL's default error handler aborts the process; every GSL status is checked here instead.
  static const bool gsl_handler_off = (gsl_set_error_handler_off(), true);
  (void)gsl_handler_off;
  PowerLawFit fit;
  fit.alpha_fixed = fixed_alpha.has_value();
  fit.n = static_cast<int>(x.size());
  const std::size_t n_params = fit.alpha_fixed ? 2 : 3;

  if (y.size() != x.size())
    return failure(fit, "power-law fit: x has " + std::to_string(x.size()) + " values but y has " +
                            std::to_string(y.size()));
  if (!y_err.empty() && y_err.size() != x.size())
    return failure(fit, "power-law fit: x has " + std::to_string(x.size()) +
                            " values but y_err has " + std::to_string(y_err.size()));
  if (fixed_alpha && !(std::isfinite(*fixed_alpha) && *fixed_alpha > 0))
    return failure(fit, "power-law fit: fixed alpha must be finite and > 0, found " +
                            std::to_string(*fixed_alpha));
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(std::isfinite(x[i]) && x[i] > 0))
      return failure(fit,
                     "power-law fit: " + describe_index("x", i, x[i]) + ": must be finite and > 0");
    if (!std::isfinite(y[i]))
      return failure(fit, "power-law fit: " + describe_index("y", i, y[i]) + ": must be finite");
    if (!y_err.empty() && !(std::isfinite(y_err[i]) && y_err[i] > 0))
      return failure(fit, "power-law fit: " + describe_index("y_err", i, y_err[i]) +
                              ": must be finite and > 0");
  }
  const std::size_t min_points = n_params + 1;
  if (x.size() < min_points)
    return failure(fit, "power-law fit: too few points: " + std::to_string(x.size()) +
                            ", need at least " + std::to_string(min_points) +
                            (fit.alpha_fixed ? " with alpha fixed" : " with alpha free"));
  if (count_distinct(x) < n_params)
    return failure(fit, "power-law fit: only " + std::to_string(count_distinct(x)) +
                            " distinct x values, need at least " + std::to_string(n_params));

  Problem p{x, y, std::vector<double>(x.size(), 1.0), sign == Sign::plus ? 1.0 : -1.0};
  if (!y_err.empty())
    for (std::size_t i = 0; i < x.size(); ++i) p.w[i] = 1 / (y_err[i] * y_err[i]);

  double alpha;
  if (fixed_alpha) {
    alpha = *fixed_alpha;
  } else {
    std::size_t best = 0;
    double best_chi2 = std::numeric_limits<double>::infinity();
    const double step = (kAlphaMax - kAlphaMin) / (kScanPoints - 1);
    for (std::size_t k = 0; k < kScanPoints; ++k) {
      const double chi2 = profile_chi2(p, kAlphaMin + step * static_cast<double>(k));
      if (chi2 < best_chi2) {
        best_chi2 = chi2;
        best = k;
      }
    }
    if (!std::isfinite(best_chi2))
      return failure(fit, "power-law fit: chi2 is not finite for any alpha in [0.05, 1.5]");
    const double lo = kAlphaMin + step * static_cast<double>(best == 0 ? 0 : best - 1);
    const double hi = kAlphaMin + step * static_cast<double>(
                                             best + 1 >= kScanPoints ? kScanPoints - 1 : best + 1);
    alpha = golden_section(p, lo, hi);
  }
  const LinearSolution lin = solve_linear(p, alpha);
  if (!lin.ok) return failure(fit, "power-law fit: linear least squares for (c, A) is singular");
  double c = lin.c, A = lin.A;
  const double profile_chi2_value = chi2_at(p, c, A, alpha);

  if (!fixed_alpha) {
    double term = 0, size = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      term = std::max(term, std::abs(A * std::pow(x[i], alpha)));
      size = std::max(size, std::abs(y[i]));
    }
    if (!(term > 1e-12 * size))
      return failure(fit,
                     "power-law fit: exponent undetermined: the fitted power-law term is 0 "
                     "(y does not vary with x)");
  }

  // GSL from the profile optimum; its optimum is kept when it is no worse and the exponent
  // stays in the search interval (else the profile optimum on the bound is kept).
  GslResult g = gsl_fit(p, c, A, alpha, !fixed_alpha);
  const bool gsl_inside =
      fixed_alpha || (std::isfinite(g.alpha) && g.alpha >= kAlphaMin && g.alpha <= kAlphaMax);
  if (gsl_inside && std::isfinite(g.c) && std::isfinite(g.A) &&
      chi2_at(p, g.c, g.A, g.alpha) <= profile_chi2_value) {
    c = g.c;
    A = g.A;
    alpha = g.alpha;
  } else {
    g = gsl_fit(p, c, A, alpha, !fixed_alpha, /*iterate=*/false);  // covariance there
  }
  if (g.singular) {
    if (fixed_alpha) return failure(fit, "power-law fit: covariance of (c, A) is singular");
    return failure(fit, "power-law fit: exponent undetermined (fitted amplitude A = " +
                            std::to_string(A) + " is too close to 0)");
  }

  const double chi2 = chi2_at(p, c, A, alpha);
  const double dof = static_cast<double>(x.size() - n_params);
  fit.c = c;
  fit.A = A;
  fit.alpha = alpha;
  fit.chi2_per_dof = chi2 / dof;
  const double scale = y_err.empty() ? fit.chi2_per_dof : 1.0;
  const std::array<double, 3> variance{g.variance[0] * scale, g.variance[1] * scale,
                                       g.variance[2] * scale};
  fit.c_err = std::sqrt(variance[0]);
  fit.A_err = std::sqrt(variance[1]);
  fit.alpha_err = std::sqrt(variance[2]);

  double ybar = 0;
  for (double v : y) ybar += v;
  ybar /= static_cast<double>(y.size());
  double ss_res = 0, ss_tot = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double r = y[i] - c - p.s * A * std::pow(x[i], alpha);
    ss_res += r * r;
    ss_tot += (y[i] - ybar) * (y[i] - ybar);
  }
  fit.r2 = ss_tot > 0 ? 1 - ss_res / ss_tot : (ss_res == 0 ? 1.0 : 0.0);

  const bool finite = std::isfinite(fit.c) && std::isfinite(fit.A) && std::isfinite(fit.alpha) &&
                      std::isfinite(fit.c_err) && std::isfinite(fit.A_err) &&
                      std::isfinite(fit.alpha_err) && std::isfinite(fit.r2) &&
                      std::isfinite(fit.chi2_per_dof);
  if (!finite) return failure(fit, "power-law fit: result is not finite");
  fit.ok = true;
  if (!fixed_alpha) {
    const double tol = 1e-6;
    if (alpha <= kAlphaMin + tol || alpha >= kAlphaMax - tol) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "warning: alpha = %g is on the bound of the search interval [%g, %g]; its "
                    "error is not meaningful",
                    alpha, kAlphaMin, kAlphaMax);
      fit.message = buf;
    }
  }
  return fit;
}

}  // namespace rheo

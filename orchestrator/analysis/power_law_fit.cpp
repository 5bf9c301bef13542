// fit_power_law: y = c + s A x^alpha by profiling alpha (linear in c, A for fixed alpha),
// then Gauss-Newton polishing and covariance from the Jacobian at the optimum.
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

template <std::size_t K>
using Matrix = std::array<std::array<double, K>, K>;

// Inverts a symmetric positive definite matrix after scaling it to unit diagonal (Cholesky).
// Returns false if it is singular to working precision.
template <std::size_t K>
bool invert_spd(const Matrix<K>& m, Matrix<K>& inverse) {
  std::array<double, K> d{};
  for (std::size_t i = 0; i < K; ++i) {
    if (!(m[i][i] > 0) || !std::isfinite(m[i][i])) return false;
    d[i] = 1 / std::sqrt(m[i][i]);
  }
  Matrix<K> l{};
  for (std::size_t i = 0; i < K; ++i) {
    for (std::size_t j = 0; j <= i; ++j) {
      double sum = m[i][j] * d[i] * d[j];
      for (std::size_t k = 0; k < j; ++k) sum -= l[i][k] * l[j][k];
      if (i == j) {
        if (!(sum > 1e-13)) return false;
        l[i][i] = std::sqrt(sum);
      } else {
        l[i][j] = sum / l[j][j];
      }
    }
  }
  // inverse of the scaled matrix = L^-T L^-1, column by column.
  for (std::size_t col = 0; col < K; ++col) {
    std::array<double, K> v{};
    for (std::size_t i = 0; i < K; ++i) {
      double sum = (i == col) ? 1.0 : 0.0;
      for (std::size_t k = 0; k < i; ++k) sum -= l[i][k] * v[k];
      v[i] = sum / l[i][i];
    }
    for (std::size_t ii = K; ii-- > 0;) {
      double sum = v[ii];
      for (std::size_t k = ii + 1; k < K; ++k) sum -= l[k][ii] * v[k];
      v[ii] = sum / l[ii][ii];
    }
    for (std::size_t i = 0; i < K; ++i) inverse[i][col] = v[i] * d[i] * d[col];
  }
  return true;
}

// J^T W J and J^T W r for the parameters (c, A[, alpha]).
template <std::size_t K>
void normal_equations(const Problem& p, double c, double A, double alpha, Matrix<K>& jtj,
                      std::array<double, K>& jtr) {
  jtj = {};
  jtr = {};
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const double xa = std::pow(p.x[i], alpha);
    std::array<double, 3> g{1.0, p.s * xa, p.s * A * xa * std::log(p.x[i])};
    const double r = p.y[i] - c - p.s * A * xa;
    for (std::size_t a = 0; a < K; ++a) {
      jtr[a] += p.w[i] * g[a] * r;
      for (std::size_t b = 0; b < K; ++b) jtj[a][b] += p.w[i] * g[a] * g[b];
    }
  }
}

// Gauss-Newton steps on (c, A, alpha), each accepted only if chi2 does not grow and alpha
// stays inside the search interval.
void polish(const Problem& p, double& c, double& A, double& alpha) {
  double chi2 = chi2_at(p, c, A, alpha);
  for (int it = 0; it < 20; ++it) {
    Matrix<3> jtj, inv;
    std::array<double, 3> jtr;
    normal_equations<3>(p, c, A, alpha, jtj, jtr);
    if (!invert_spd<3>(jtj, inv)) return;
    std::array<double, 3> step{};
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) step[a] += inv[a][b] * jtr[b];
    const double c1 = c + step[0], A1 = A + step[1], alpha1 = alpha + step[2];
    if (!(alpha1 >= kAlphaMin && alpha1 <= kAlphaMax)) return;
    const double chi2_new = chi2_at(p, c1, A1, alpha1);
    if (!(chi2_new <= chi2)) return;
    const bool stalled = chi2_new == chi2;
    c = c1;
    A = A1;
    alpha = alpha1;
    chi2 = chi2_new;
    if (stalled) return;
  }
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
  if (!fixed_alpha) polish(p, c, A, alpha);

  const double chi2 = chi2_at(p, c, A, alpha);
  const double dof = static_cast<double>(x.size() - n_params);
  fit.c = c;
  fit.A = A;
  fit.alpha = alpha;
  fit.chi2_per_dof = chi2 / dof;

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

  std::array<double, 3> variance{};
  const double scale = y_err.empty() ? fit.chi2_per_dof : 1.0;
  if (fixed_alpha) {
    Matrix<2> jtj, inv;
    std::array<double, 2> jtr;
    normal_equations<2>(p, c, A, alpha, jtj, jtr);
    if (!invert_spd<2>(jtj, inv))
      return failure(fit, "power-law fit: covariance of (c, A) is singular");
    variance = {inv[0][0] * scale, inv[1][1] * scale, 0.0};
  } else {
    Matrix<3> jtj, inv;
    std::array<double, 3> jtr;
    normal_equations<3>(p, c, A, alpha, jtj, jtr);
    if (!invert_spd<3>(jtj, inv))
      return failure(fit, "power-law fit: exponent undetermined (fitted amplitude A = " +
                              std::to_string(A) + " is too close to 0)");
    variance = {inv[0][0] * scale, inv[1][1] * scale, inv[2][2] * scale};
  }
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

#pragma once
// Rheology analysis: power-law fits of mu(I) and phi(I) per (P, N) state, their formatting,
// and gnuplot figures. Pure computation on plain structs; no database I/O (the CLI reads the
// `points` view and converts its rows to RheologyPoint).
//
// Model (paper, Results): mu(I) = mu_c + A_mu I^alpha_mu,  phi(I) = phi_c - A_phi I^alpha_phi.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rheo {

/// Sign of the power-law term: plus: y = c + A x^alpha; minus: y = c - A x^alpha.
enum class Sign { plus, minus };

/// Search interval of a free exponent.
inline constexpr double kAlphaMin = 0.05;
inline constexpr double kAlphaMax = 1.5;

/// Result of fit_power_law. When ok is false the numbers are NaN and message says why.
/// When ok is true all numbers are finite; message may still carry a warning (e.g. the
/// exponent ended on a bound of [kAlphaMin, kAlphaMax], where its error is not meaningful).
struct PowerLawFit {
  double c = 0, A = 0, alpha = 0;
  double c_err = 0, A_err = 0, alpha_err = 0;  ///< 1-sigma, from the covariance matrix
  double r2 = 0;            ///< 1 - SS_res/SS_tot on the raw (unweighted) y values
  double chi2_per_dof = 0;  ///< sum(w r^2)/(n - parameters); w = 1/y_err^2 or 1 if unweighted
  int n = 0;                ///< points used
  bool alpha_fixed = false;
  bool ok = false;
  std::string message;
};

/// Least-squares fit of y = c +/- A x^alpha.
/// Y_ERR empty: unweighted, parameter errors scaled by sqrt(chi2/dof). Otherwise it must have
/// x.size() entries, all finite and > 0; weights are 1/y_err^2 and errors are absolute
/// (not rescaled by chi2/dof). FIXED_ALPHA set: only (c, A) are fitted.
/// Requirements (else ok = false with a message, never a throw): sizes equal, x finite and
/// > 0, y finite, at least 3 points (4 with alpha free), at least 2 (3) distinct x values,
/// fixed alpha finite and > 0.
/// Method: for fixed alpha the model is linear in (c, A); chi2(alpha) is profiled on a dense
/// scan of [kAlphaMin, kAlphaMax] and refined by golden section around the best scan point (a
/// global starting point), then GSL's gsl_multifit_nlinear (trust-region Levenberg-Marquardt)
/// minimises chi2 on all parameters. Errors from (J^T W J)^-1 at the optimum
/// (gsl_multifit_nlinear_covar). Turns GSL's abort-on-error handler off for the process.
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& y_err, Sign sign,
                          std::optional<double> fixed_alpha);

/// One row of the `points` view: realization-averaged observables at applied (P, N, mu_ext).
struct RheologyPoint {
  double P = 0;
  long long N = 0;
  double mu_ext = 0;
  double I = 0, I_err = 0, mu = 0, mu_err = 0, phi = 0, phi_err = 0;
  bool usable = true;
};

struct FitOptions {
  double I_min = 6e-3;  ///< points with I_min < I < I_max (strict, as in the paper) are fitted
  double I_max = 6e-2;
  std::optional<double> fixed_alpha_mu;   ///< e.g. 0.35 (DeGiuli et al.)
  std::optional<double> fixed_alpha_phi;  ///< normally free
  bool include_unusable = false;          ///< fit points with usable == false too
  /// Weight by 1/err^2 when every fitted point of a state has a finite err > 0; otherwise (or
  /// when false) that observable's fit is unweighted and its message says so.
  bool weighted = true;
  /// Also fit all states with P < pooled_P_max together (the paper's curves collapse there);
  /// emitted only when at least two states qualify. nullopt: no pooled fit.
  std::optional<double> pooled_P_max = 1e-3;
};

/// Fits of one (P, N) state, or of the pooled low-pressure states.
struct StateFit {
  double P = 0;     ///< applied pressure; for the pooled row, the largest P pooled
  long long N = 0;  ///< for the pooled row, 0
  bool pooled = false;
  int n_points = 0;    ///< points inside the I range that passed the filters
  int n_excluded = 0;  ///< points of this state dropped: outside the I range, unusable, non-finite
  double I_min = 0, I_max = 0;  ///< the I range fitted (FitOptions), for drawing the curves
  std::vector<std::pair<double, long long>> members;  ///< pooled row: the (P, N) states pooled
  PowerLawFit mu;   ///< mu_c = mu.c, A_mu = mu.A, alpha_mu = mu.alpha
  PowerLawFit phi;  ///< phi_c = phi.c, A_phi = phi.A, alpha_phi = phi.alpha
};

/// Groups POINTS by (P, N) (P equal to a relative 1e-9), filters them (I range, usable,
/// finite I/mu/phi) and fits mu and phi for each state; states with too few points appear
/// with ok = false fits. Rows are sorted by P then N; the pooled row, if any, comes last.
/// Throws std::invalid_argument if the options are inconsistent (I_min >= I_max, I_max <= 0).
std::vector<StateFit> fit_rheology(const std::vector<RheologyPoint>& points,
                                   const FitOptions& options = {});

enum class Format { table, csv, json };

/// Renders FITS. Columns (csv header, json keys): P, N, pooled, n_points, mu_c, mu_c_err, A_mu,
/// A_mu_err, alpha_mu, alpha_mu_err, alpha_mu_fixed, R2_mu, chi2_mu, ok_mu, phi_c, phi_c_err,
/// A_phi, A_phi_err, alpha_phi, alpha_phi_err, alpha_phi_fixed, R2_phi, chi2_phi, ok_phi, message.
/// A fit that is not ok renders as "-" (table), empty (csv) or null (json); json is an array of
/// objects, the pooled row having "P": null, "N": null and "P_max".
std::string format_fits(const std::vector<StateFit>& fits, Format format);

/// Parses "table", "csv" or "json"; throws std::invalid_argument naming the bad value.
Format parse_format(const std::string& name);

struct PlotFiles {
  std::filesystem::path script;              ///< <prefix>.gp
  std::filesystem::path data;                ///< <prefix>.dat
  std::optional<std::filesystem::path> png;  ///< <prefix>.png when gnuplot ran successfully
  std::string message;  ///< why there is no png (gnuplot not on PATH), empty otherwise
};

/// Writes <out_prefix>.dat (the points, one gnuplot data block per (P, N) state, then the
/// fitted curves sampled over the fitted I range) and <out_prefix>.gp, a self-contained gnuplot
/// script drawing a 2x2 figure: mu(I), phi(I) (log I, error bars, fitted curves; unusable
/// points as open symbols), mu - mu_c and phi_c - phi (log-log). The script refers to the data
/// file by its name, relative to the script's own directory, so the pair can be moved
/// together; run it as `cd DIR && gnuplot NAME.gp`.
/// If gnuplot is on PATH it is run (posix_spawnp with an argument vector, in the script's
/// directory) and produces <out_prefix>.png (pngcairo, else png terminal).
/// Throws std::runtime_error with the path on I/O failure, or if gnuplot exits unsuccessfully.
PlotFiles write_rheology_plot(const std::vector<RheologyPoint>& points,
                              const std::vector<StateFit>& fits,
                              const std::filesystem::path& out_prefix);

// --- Inertial-number convention ---------------------------------------------------------------

/// Which inertial number a fit uses. The database has both: `I` = g d sqrt(rho_p / P) with g
/// the engineering shear rate (standard), and `I_paper` = gdot_paper (d/2) sqrt(rho_p / P) =
/// I / 4, the paper's formula. The paper's fit window 6e-3 < I < 6e-2 is in its own I.
enum class IConvention { paper, standard };
std::string to_string(IConvention convention);            ///< "paper" | "standard"
IConvention parse_i_convention(const std::string& name);  ///< throws std::invalid_argument
/// The `points`/`runs` column holding that convention's I: "I_paper" or "I".
std::string i_column(IConvention convention);

// --- Agreement of per-state parameters ----------------------------------------------------------

/// Whether values with 1-sigma errors agree with one common value: the inverse-variance
/// weighted mean, chi2 = sum ((v - mean)/err)^2 with n - 1 degrees of freedom and its
/// p-value (GSL's gsl_cdf_chisq_Q). agree = p_value >= p_threshold. Entries whose value or
/// error is not finite or whose error is not > 0 are skipped (n counts the others); with
/// n < 2, ok is false.
struct AgreementTest {
  int n = 0;
  double mean = 0, mean_err = 0, chi2 = 0, p_value = 0;
  int dof = 0;
  bool agree = false;
  bool ok = false;
  std::string message;
};
AgreementTest test_agreement(const std::vector<double>& values, const std::vector<double>& errors,
                             double p_threshold = 0.05);

// --- Fluctuation scaling
// --------------------------------------------------------------------------

/// The paper's fluctuation-scaling exponents of one property: N^a P^b Delta = (P^c I)^d, and
/// its fitted d (whole range) and d+ (high-I range, where the paper reports one), with
/// e = d (c - 1/2) - b. Unreported values are NaN.
struct ScalingExponents {
  std::string
      property;       ///< runs/points column stem: pressure, shear_rate, tau, N1, N0, phi, Z, a_c
  std::string label;  ///< for figures: P, shear rate, tau, N_1, N_0, phi, Z, a_c
  double a = 0.5, b = 0, c = 0;
  double paper_d = 0, paper_d_err = 0, paper_e = 0;
  double paper_d_high = 0, paper_d_high_err = 0, paper_e_high = 0;
};
/// The paper's table (variance Delta, not the relative variance), in the order above.
const std::vector<ScalingExponents>& paper_scaling_exponents();

/// One (P, N, mu_ext) point's variance Delta of a property (mean over its done realizations
/// of the steady-state population variance, the `X_var` columns of `runs`).
struct FluctuationPoint {
  double P = 0;
  long long N = 0;
  double I = 0;  ///< in the fit's convention
  double delta = 0;
  bool usable = true;
};

/// Fit of log10(N^a P^b Delta) = log10(K) + d log10(P^c I), unweighted linear least squares
/// (GSL gsl_fit_linear; errors from the residual scatter, as the paper's regression), over
/// points with I_lo <= I < I_hi.
struct FluctuationFit {
  std::string property;
  std::string range;  ///< "all", "low" (I < split) or "high" (I >= split)
  double a = 0, b = 0, c = 0;
  double I_lo = 0, I_hi = 0;  ///< the I range of the fit (0 / inf: open)
  int n = 0;
  double d = 0, d_err = 0, log10_K = 0, log10_K_err = 0, e = 0, e_err = 0, r2 = 0;
  bool ok = false;
  std::string message;
};

struct FluctuationOptions {
  std::optional<double> split_I;  ///< also fit I < split and I >= split separately
  bool include_unusable = false;
};

/// Fits one property: the whole range, and with split_I the two ranges. Points with a
/// non-finite or non-positive I, Delta or P are skipped; at least 3 points are needed.
std::vector<FluctuationFit> fit_fluctuation(const std::vector<FluctuationPoint>& points,
                                            const ScalingExponents& exponents,
                                            const FluctuationOptions& options = {});

/// x = P^c I and y = N^a P^b Delta of a point (the scaled axes of the paper's figure).
double scaled_x(const FluctuationPoint& p, const ScalingExponents& e);
double scaled_y(const FluctuationPoint& p, const ScalingExponents& e);

}  // namespace rheo

// analyse_campaign / store_analysis: the analysis of one campaign from the public views, and
// its storage in the analysis_* tables (db/migrations/004_fits.sql).
#include "rheo/analysis_db.hpp"

#include <cmath>
#include <limits>

#include "cell_text.hpp"
#include "fit_columns.hpp"

namespace rheo {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json cell(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json fit_cells_ok(const PowerLawFit& f, double v) {
  return f.ok ? cell(v) : json(nullptr);
}

/// The analysis_fits columns: the state, its fit columns (fit_columns.hpp) and how it was fitted.
std::vector<std::string> fit_table_columns() {
  std::vector<std::string> columns{"campaign", "variant", "P",        "N",
                                   "pooled",   "members", "n_points", "n_excluded"};
  for (const analysis_detail::FitQuantity& q : analysis_detail::kFitQuantities)
    for (const analysis_detail::FitColumn& column : analysis_detail::kFitColumns)
      columns.push_back(analysis_detail::fit_column_name(column, q.name));
  for (const char* column : {"message", "I_convention", "I_min", "I_max", "fitted_at"})
    columns.emplace_back(column);
  return columns;
}

void add_state_rows(Store::AnalysisRows& t, const std::string& campaign, const std::string& variant,
                    const std::vector<StateFit>& fits, const AnalysisOptions& o,
                    const std::string& fitted_at) {
  for (const StateFit& f : fits) {
    std::string members;
    for (const auto& [P, N] : f.members)
      members +=
          (members.empty() ? "" : " ") + analysis_detail::format_g(P, 6) + ":" + std::to_string(N);
    std::vector<json> row{
        campaign,         variant, cell(f.P),  f.pooled ? json(nullptr) : json(f.N),
        f.pooled ? 1 : 0, members, f.n_points, f.n_excluded};
    for (const analysis_detail::FitQuantity& q : analysis_detail::kFitQuantities) {
      const PowerLawFit& pl = f.*q.fit;
      for (const analysis_detail::FitColumn& column : analysis_detail::kFitColumns) {
        if (analysis_detail::is_fit_flag(column.field))
          row.emplace_back(analysis_detail::fit_flag(pl, column.field) ? 1 : 0);
        else
          row.push_back(fit_cells_ok(pl, analysis_detail::fit_number(pl, column.field)));
      }
    }
    row.emplace_back(analysis_detail::fit_message(f));
    row.emplace_back(to_string(o.convention));
    row.emplace_back(o.fit.I_min);
    row.emplace_back(o.fit.I_max);
    row.emplace_back(fitted_at);
    t.rows.push_back(std::move(row));
  }
}

// Per-state parameters of the states pooled in FITS (P < pooled_P_max), tested for agreement.
void add_agreement(std::vector<ParameterAgreement>& out, const std::string& variant,
                   const std::vector<StateFit>& fits, double P_max) {
  struct Param {
    const char* name;
    bool mu;
    int which;  // 0 c, 1 A, 2 alpha
  };
  const Param params[] = {{"mu_c", true, 0},   {"A_mu", true, 1},   {"alpha_mu", true, 2},
                          {"phi_c", false, 0}, {"A_phi", false, 1}, {"alpha_phi", false, 2}};
  for (const Param& p : params) {
    std::vector<double> v, e;
    bool fixed = false;
    for (const StateFit& f : fits) {
      if (f.pooled || !(f.P < P_max)) continue;
      const PowerLawFit& pl = p.mu ? f.mu : f.phi;
      if (pl.alpha_fixed && p.which == 2) fixed = true;
      if (!pl.ok) continue;
      v.push_back(p.which == 0 ? pl.c : p.which == 1 ? pl.A : pl.alpha);
      e.push_back(p.which == 0 ? pl.c_err : p.which == 1 ? pl.A_err : pl.alpha_err);
    }
    if (fixed) continue;
    out.push_back({variant, p.name, P_max, test_agreement(v, e)});
  }
}

}  // namespace

CampaignAnalysis analyse_campaign(const Store& store, const std::string& campaign,
                                  const AnalysisOptions& options) {
  CampaignAnalysis a;
  a.campaign = campaign;
  a.options = options;
  const IConvention convention = options.convention;
  for (const RheologyPointRow& r : store.rheology_points(campaign)) {
    PointRow p;
    p.fit.P = r.P;
    p.fit.N = r.N;
    p.fit.mu_ext = r.mu_ext;
    p.fit.I = in_convention(convention, r.I, r.I_paper);
    p.fit.I_err = in_convention(convention, r.I_err, r.I_paper_err);
    p.fit.mu = r.mu.value_or(kNaN);
    p.fit.mu_err = r.mu_err.value_or(kNaN);
    p.fit.phi = r.phi.value_or(kNaN);
    p.fit.phi_err = r.phi_err.value_or(kNaN);
    p.fit.usable = r.usable;
    p.I_standard = r.I.value_or(kNaN);
    p.I_paper = r.I_paper.value_or(kNaN);
    p.Z = r.Z.value_or(kNaN);
    p.Z_err = r.Z_err.value_or(kNaN);
    p.N1_P = r.N1_P.value_or(kNaN);
    p.N1_P_err = r.N1_P_err.value_or(kNaN);
    p.N0_P = r.N0_P.value_or(kNaN);
    p.N0_P_err = r.N0_P_err.value_or(kNaN);
    p.n_realizations = r.n_realizations;
    p.n_done = r.n_done;
    p.n_arrested = r.n_arrested;
    p.n_not_simple_shear = r.n_not_simple_shear;
    p.n_failed = r.n_failed;
    a.points.push_back(p);
  }
  std::vector<RheologyPoint> fit_points;
  for (const auto& p : a.points) fit_points.push_back(p.fit);

  FitOptions free = options.fit;
  free.fixed_alpha_mu.reset();
  FitOptions fixed = options.fit;
  fixed.fixed_alpha_mu = options.fixed_alpha_mu;
  a.free_fits = fit_rheology(fit_points, free);
  a.fixed_fits = fit_rheology(fit_points, fixed);
  if (options.fit.pooled_P_max) {
    add_agreement(a.agreement, "free", a.free_fits, *options.fit.pooled_P_max);
    add_agreement(a.agreement, "fixed", a.fixed_fits, *options.fit.pooled_P_max);
  }

  // Variances: mean over each point's done realizations of the runs' X_var.
  const auto& table = paper_scaling_exponents();
  std::vector<std::string> properties;
  properties.reserve(table.size());
  for (const auto& e : table) properties.push_back(e.property);
  const auto variances = store.point_variances(campaign, properties);
  for (std::size_t k = 0; k < table.size(); ++k) {
    auto& pts = a.fluctuation_points[table[k].property];
    for (const PointVarianceRow& r : variances) {
      FluctuationPoint fp;
      fp.P = r.P;
      fp.N = r.N;
      fp.usable = r.usable;
      fp.I = in_convention(convention, r.I, r.I_paper);
      fp.delta = r.mean_variance[k].value_or(kNaN);
      if (std::isfinite(fp.delta)) pts.push_back(fp);
    }
    for (auto& f : fit_fluctuation(pts, table[k], options.fluctuations))
      a.fluctuation_fits.push_back(std::move(f));
  }

  // The jamming reference and Z - Z_J against P^-1/2 I (I in the analysis convention).
  for (const JammingRow& r : store.jamming_rows(campaign)) {
    JammingReference j;
    j.P = r.P;
    j.N = r.N;
    j.n_realizations = r.n_realizations;
    j.n_jammed = r.n_jammed;
    j.n_failed = r.n_failed;
    j.Z_J = r.Z_J.value_or(kNaN);
    j.Z_J_err = r.Z_J_err.value_or(kNaN);
    j.phi_J = r.phi_J.value_or(kNaN);
    j.phi_J_err = r.phi_J_err.value_or(kNaN);
    a.jamming.push_back(j);
  }
  std::vector<ZhatPoint> zhat_points;
  for (const auto& p : a.points) {
    zhat_points.push_back({p.fit.P, p.fit.N, p.fit.I, p.Z, p.Z_err, p.fit.usable});
  }
  a.zhat_fits = fit_zhat(zhat_points, a.jamming, options.fit.include_unusable);
  return a;
}

void store_analysis(Store& store, const CampaignAnalysis& a, const std::string& fitted_at) {
  Store::AnalysisRows fits{"analysis_fits", fit_table_columns(), {}};
  add_state_rows(fits, a.campaign, "free", a.free_fits, a.options, fitted_at);
  add_state_rows(fits, a.campaign, "fixed", a.fixed_fits, a.options, fitted_at);

  Store::AnalysisRows agreement{
      "analysis_agreement",
      {"campaign", "variant", "parameter", "P_max", "n_states", "mean", "mean_err", "chi2", "dof",
       "p_value", "agree", "message", "fitted_at"},
      {}};
  for (const auto& g : a.agreement) {
    const auto& t = g.test;
    agreement.rows.push_back(
        {a.campaign, g.variant, g.parameter, g.P_max, t.n, t.ok ? cell(t.mean) : json(nullptr),
         t.ok ? cell(t.mean_err) : json(nullptr), t.ok ? cell(t.chi2) : json(nullptr),
         t.ok ? json(t.dof) : json(nullptr), t.ok ? cell(t.p_value) : json(nullptr),
         t.ok ? json(t.agree ? 1 : 0) : json(nullptr), t.message, fitted_at});
  }

  Store::AnalysisRows fluct{
      "analysis_fluctuation_fits",
      {"campaign",     "property", "range", "a",       "b",           "c",       "I_lo",
       "I_hi",         "n_points", "d",     "d_err",   "e",           "e_err",   "log10_K",
       "log10_K_err",  "R2",       "ok",    "paper_d", "paper_d_err", "paper_e", "message",
       "I_convention", "fitted_at"},
      {}};
  for (const auto& f : a.fluctuation_fits) {
    const ScalingExponents* ex = nullptr;
    for (const auto& e : paper_scaling_exponents())
      if (e.property == f.property) ex = &e;
    const bool high = f.range == "high";
    fluct.rows.push_back({a.campaign,
                          f.property,
                          f.range,
                          f.a,
                          f.b,
                          f.c,
                          f.I_lo > 0 ? cell(f.I_lo) : json(nullptr),
                          cell(f.I_hi),
                          f.n,
                          cell(f.d),
                          cell(f.d_err),
                          cell(f.e),
                          cell(f.e_err),
                          cell(f.log10_K),
                          cell(f.log10_K_err),
                          cell(f.r2),
                          f.ok ? 1 : 0,
                          ex ? cell(high ? ex->paper_d_high : ex->paper_d) : json(nullptr),
                          ex ? cell(high ? ex->paper_d_high_err : ex->paper_d_err) : json(nullptr),
                          ex ? cell(high ? ex->paper_e_high : ex->paper_e) : json(nullptr),
                          f.message,
                          to_string(a.options.convention),
                          fitted_at});
  }
  Store::AnalysisRows zhat{
      "analysis_zhat_fits",
      {"campaign",        "P",     "N",        "Z_J",     "Z_J_err",     "n_jamming",
       "n_points",        "A_Z",   "A_Z_err",  "alpha_Z", "alpha_Z_err", "Z_J_shift_A",
       "Z_J_shift_alpha", "R2",    "chi2",     "ok",      "message",     "I_convention",
       "x_min",           "x_max", "fitted_at"},
      {}};
  for (const ZhatFit& z : a.zhat_fits) {
    const PowerLawFit& f = z.fit;
    zhat.rows.push_back({a.campaign,
                         z.P,
                         z.N,
                         cell(z.Z_J),
                         cell(z.Z_J_err),
                         z.n_jamming,
                         z.n_points,
                         fit_cells_ok(f, f.A),
                         fit_cells_ok(f, f.A_err),
                         fit_cells_ok(f, f.alpha),
                         fit_cells_ok(f, f.alpha_err),
                         fit_cells_ok(f, z.shift_A),
                         fit_cells_ok(f, z.shift_alpha),
                         fit_cells_ok(f, f.r2),
                         fit_cells_ok(f, f.chi2_per_dof),
                         z.ok ? 1 : 0,
                         z.message,
                         to_string(a.options.convention),
                         z.n_points > 0 ? cell(z.x_min) : json(nullptr),
                         z.n_points > 0 ? cell(z.x_max) : json(nullptr),
                         fitted_at});
  }
  store.replace_analysis_rows(a.campaign, {fits, agreement, fluct, zhat});
}

}  // namespace rheo

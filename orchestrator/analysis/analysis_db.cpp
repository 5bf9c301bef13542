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

double num(const json& cell) {
  return cell.is_number() ? cell.get<double>() : kNaN;
}

int int_of(const json& cell) {
  return cell.is_number() ? static_cast<int>(cell.get<double>()) : 0;
}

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

std::string sql_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

std::vector<std::string> campaign_names(const Store& store) {
  std::vector<std::string> names;
  for (const auto& row : store.query("SELECT name FROM campaigns ORDER BY campaign_id").rows)
    if (row[0].is_string()) names.push_back(row[0].get<std::string>());
  return names;
}

CampaignAnalysis analyse_campaign(const Store& store, const std::string& campaign,
                                  const AnalysisOptions& options) {
  CampaignAnalysis a;
  a.campaign = campaign;
  a.options = options;
  const std::string icol = i_column(options.convention);
  const std::string where = " WHERE campaign = " + sql_quote(campaign);
  const auto rows =
      store.query("SELECT P, N, mu_ext, \"" + icol + "\", \"" + icol +
                  "_err\", mu, mu_err, phi, phi_err, usable, I, I_paper, Z, Z_err, N1_P, "
                  "N1_P_err, N0_P, N0_P_err, n_realizations, n_done, n_arrested, "
                  "n_not_simple_shear, n_failed FROM points" +
                  where + " ORDER BY P, N, mu_ext");
  for (const auto& r : rows.rows) {
    PointRow p;
    p.fit.P = num(r[0]);
    p.fit.N = r[1].is_number() ? r[1].get<long long>() : 0;
    p.fit.mu_ext = num(r[2]);
    p.fit.I = num(r[3]);
    p.fit.I_err = num(r[4]);
    p.fit.mu = num(r[5]);
    p.fit.mu_err = num(r[6]);
    p.fit.phi = num(r[7]);
    p.fit.phi_err = num(r[8]);
    p.fit.usable = r[9].is_number() && r[9].get<double>() != 0;
    p.I_standard = num(r[10]);
    p.I_paper = num(r[11]);
    p.Z = num(r[12]);
    p.Z_err = num(r[13]);
    p.N1_P = num(r[14]);
    p.N1_P_err = num(r[15]);
    p.N0_P = num(r[16]);
    p.N0_P_err = num(r[17]);
    p.n_realizations = int_of(r[18]);
    p.n_done = int_of(r[19]);
    p.n_arrested = int_of(r[20]);
    p.n_not_simple_shear = int_of(r[21]);
    p.n_failed = int_of(r[22]);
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
  std::string select = "SELECT p.P, p.N, p.mu_ext, p.usable, p.\"" + icol + "\"";
  for (const auto& e : table) select += ", avg(r.\"" + e.property + "_var\")";
  select +=
      " FROM points p JOIN runs r ON r.P = p.P AND r.N = p.N AND r.mu_ext = p.mu_ext AND "
      "r.status = 'done' AND r.kind = 'shear' AND r.job_id IN (SELECT cj.job_id FROM "
      "campaign_jobs cj JOIN campaigns c USING (campaign_id) WHERE c.name = p.campaign AND "
      "cj.in_campaign = 1) "  // not runs.campaign: one campaign per job (the newest)
      "WHERE p.campaign = " +
      sql_quote(campaign) +
      " GROUP BY p.state_index, p.P, p.N, p.mu_ext ORDER BY p.P, p.N, p.mu_ext";
  const auto var_rows = store.query(select);
  for (std::size_t k = 0; k < table.size(); ++k) {
    auto& pts = a.fluctuation_points[table[k].property];
    for (const auto& r : var_rows.rows) {
      FluctuationPoint fp;
      fp.P = num(r[0]);
      fp.N = r[1].is_number() ? r[1].get<long long>() : 0;
      fp.usable = r[3].is_number() && r[3].get<double>() != 0;
      fp.I = num(r[4]);
      fp.delta = num(r[5 + k]);
      if (std::isfinite(fp.delta)) pts.push_back(fp);
    }
    for (auto& f : fit_fluctuation(pts, table[k], options.fluctuations))
      a.fluctuation_fits.push_back(std::move(f));
  }

  // The jamming reference and Z - Z_J against P^-1/2 I (I in the analysis convention).
  for (const auto& r : store
                           .query("SELECT P, N, n_realizations, n_jammed, n_failed, Z_J, Z_J_err, "
                                  "phi_J, phi_J_err FROM jamming" +
                                  where + " ORDER BY P, N")
                           .rows) {
    JammingReference j;
    j.P = num(r[0]);
    j.N = r[1].is_number() ? r[1].get<long long>() : 0;
    j.n_realizations = int_of(r[2]);
    j.n_jammed = int_of(r[3]);
    j.n_failed = int_of(r[4]);
    j.Z_J = num(r[5]);
    j.Z_J_err = num(r[6]);
    j.phi_J = num(r[7]);
    j.phi_J_err = num(r[8]);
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

// The report's tables: the fits, their agreement, the fluctuation exponents, the jamming
// reference and Z - Z_J fits, the points, the placement targets and the jobs.
#include "report_tables.hpp"

#include <cmath>
#include <limits>

#include "cell_text.hpp"
#include "fit_columns.hpp"
#include "rheo/placement_role.hpp"
#include "rheo/util/encode.hpp"

namespace rheo::analysis_detail {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Table fits_table(const CampaignAnalysis& a, const AnalysisOptions& o, const std::string& icol) {
  Table t;
  t.name = "fits";
  t.title = "Power-law fits per state";
  t.caption =
      "mu(I) = mu_c + A_mu I<sup>alpha_mu</sup> and phi(I) = phi_c - A_phi "
      "I<sup>alpha_phi</sup>, I = " +
      util::html_escape(icol) + " in " + finite_g(o.fit.I_min) + " &lt; I &lt; " +
      finite_g(o.fit.I_max) +
      ", usable points only, weighted by 1/err<sup>2</sup>. variant free: alpha_mu "
      "fitted; fixed: alpha_mu = " +
      finite_g(o.fixed_alpha_mu) + ". The same columns as the <code>fits</code> view.";
  t.columns = {"variant", "P", "N", "pooled", "n_points"};
  t.html_columns = {"variant", "P", "N", "points"};
  for (const FitQuantity& q : kFitQuantities) {
    for (const FitColumn& column : kFitColumns) {
      if (is_fit_flag(column.field)) continue;
      t.columns.push_back(fit_column_name(column, q.name));
      if (column.summary) t.html_columns.push_back(fit_column_name(column, q.name));
    }
  }
  t.columns.emplace_back("message");
  t.html_columns.emplace_back("message");
  for (const char* variant : {"free", "fixed"}) {
    const auto& fits = std::string(variant) == "free" ? a.free_fits : a.fixed_fits;
    for (const StateFit& f : fits) {
      const std::string message = fit_message(f);
      std::vector<std::string> row{variant, finite_g(f.P), f.pooled ? "" : std::to_string(f.N),
                                   f.pooled ? "1" : "0", std::to_string(f.n_points)};
      std::vector<std::string> html{
          variant,
          f.pooled ? "pooled P &lt; " + finite_g(o.fit.pooled_P_max.value_or(f.P), 3)
                   : finite_g(f.P, 3),
          f.pooled ? "all" : std::to_string(f.N), std::to_string(f.n_points)};
      for (const FitQuantity& q : kFitQuantities) {
        const PowerLawFit& pl = f.*q.fit;
        for (const FitColumn& column : kFitColumns) {
          if (is_fit_flag(column.field)) continue;
          const double value = fit_number(pl, column.field);
          // A fixed exponent has no error: its cell is empty.
          const bool fixed_error = column.field == FitField::alpha_err && pl.alpha_fixed;
          row.push_back(pl.ok && !fixed_error ? finite_g(value) : std::string());
          if (!column.summary) continue;
          if (column.field == FitField::alpha && pl.alpha_fixed)
            html.push_back(finite_g(value, 3) + " (fixed)");
          else if (!pl.ok)
            html.emplace_back("&ndash;");
          else if (column.error == column.field)
            html.push_back(finite_g(value, 4));
          else
            html.push_back(plus_minus(value, fit_number(pl, column.error)));
        }
      }
      row.push_back(message);
      html.push_back(util::html_escape(message));
      t.rows.push_back(std::move(row));
      t.html.push_back(std::move(html));
    }
  }
  return t;
}

Table fit_agreement_table(const CampaignAnalysis& a, const AnalysisOptions& o) {
  Table t;
  t.name = "fit_agreement";
  t.title = "Do the pooled states agree?";
  t.caption = "For the states with P &lt; " + finite_g(o.fit.pooled_P_max.value_or(0)) +
              " (the paper: mu(I), phi(I) independent of N and P there): each parameter's "
              "inverse-variance weighted mean, chi<sup>2</sup> of the per-state values about it "
              "and its p-value; agree = p &ge; 0.05.";
  t.columns = {"variant", "parameter", "n_states", "mean", "mean_err",
               "chi2",    "dof",       "p_value",  "agree"};
  t.html_columns = {"variant", "parameter", "states", "weighted mean", "chi2", "dof", "p", "agree"};
  for (const auto& ag : a.agreement) {
    const auto& x = ag.test;
    t.rows.push_back({ag.variant, ag.parameter, std::to_string(x.n), x.ok ? finite_g(x.mean) : "",
                      x.ok ? finite_g(x.mean_err) : "", x.ok ? finite_g(x.chi2) : "",
                      x.ok ? std::to_string(x.dof) : "", x.ok ? finite_g(x.p_value) : "",
                      x.ok ? (x.agree ? "1" : "0") : ""});
    t.html.push_back(
        {ag.variant, ag.parameter, std::to_string(x.n),
         x.ok ? plus_minus(x.mean, x.mean_err) : "&ndash;", x.ok ? finite_g(x.chi2, 3) : "&ndash;",
         x.ok ? std::to_string(x.dof) : "&ndash;", x.ok ? finite_g(x.p_value, 3) : "&ndash;",
         x.ok ? (x.agree ? "yes" : "<b>no</b>") : util::html_escape(x.message)});
  }
  return t;
}

Table fluctuation_exponents_table(const CampaignAnalysis& a) {
  Table t;
  t.name = "fluctuation_exponents";
  t.title = "Fluctuation scaling exponents";
  t.caption =
      "Fits of N<sup>a</sup> P<sup>b</sup> &Delta; = K (P<sup>c</sup> I)<sup>d</sup> "
      "(log-log linear regression over usable points), e = d (c - 1/2) - b, beside the "
      "paper's values (d and e for the whole or low range, d<sup>+</sup> and "
      "e<sup>+</sup> for the high range).";
  t.columns = {"property", "range",    "I_lo",    "I_hi",        "a",      "b",
               "c",        "n_points", "d",       "d_err",       "e",      "e_err",
               "log10_K",  "R2",       "paper_d", "paper_d_err", "paper_e"};
  t.html_columns = {"property", "range", "a", "b", "c", "points", "d", "e", "paper d", "paper e"};
  for (const auto& f : a.fluctuation_fits) {
    const ScalingExponents* ex = nullptr;
    for (const auto& e : paper_scaling_exponents())
      if (e.property == f.property) ex = &e;
    const bool high = f.range == "high";
    const double pd = high ? ex->paper_d_high : ex->paper_d;
    const double pde = high ? ex->paper_d_high_err : ex->paper_d_err;
    const double pe = high ? ex->paper_e_high : ex->paper_e;
    t.rows.push_back({f.property, f.range, f.I_lo > 0 ? finite_g(f.I_lo) : "",
                      std::isfinite(f.I_hi) ? finite_g(f.I_hi) : "", finite_g(f.a), finite_g(f.b),
                      finite_g(f.c), std::to_string(f.n), finite_g(f.d), finite_g(f.d_err),
                      finite_g(f.e), finite_g(f.e_err), finite_g(f.log10_K), finite_g(f.r2),
                      finite_g(pd), finite_g(pde), finite_g(pe)});
    t.html.push_back({util::html_escape(ex->label), f.range, finite_g(f.a), finite_g(f.b),
                      finite_g(f.c), std::to_string(f.n),
                      f.ok ? plus_minus(f.d, f.d_err) : util::html_escape(f.message),
                      f.ok ? plus_minus(f.e, f.e_err) : "&ndash;",
                      std::isfinite(pd) ? plus_minus(pd, pde) : "&ndash;",
                      std::isfinite(pe) ? finite_g(pe) : "&ndash;"});
  }
  return t;
}

Table jamming_table(const CampaignAnalysis& a) {
  Table t;
  t.name = "jamming";
  t.title = "Jamming reference Z_J(P, N)";
  t.caption =
      "Isotropic jobs of each state (compressed at P without shear until jammed; "
      "<code>jamming</code> view): Z_J and phi_J are means over the jammed realizations, "
      "errors their standard deviation over sqrt(n) (none with one realization). Z counts "
      "every particle, rattlers included, as in the shear runs.";
  t.columns = {"P",   "N",       "n_realizations", "n_jammed", "n_failed",
               "Z_J", "Z_J_err", "phi_J",          "phi_J_err"};
  t.html_columns = {"P", "N", "jammed", "failed", "Z_J", "phi_J"};
  for (const auto& j : a.jamming) {
    t.rows.push_back({finite_g(j.P), std::to_string(j.N), std::to_string(j.n_realizations),
                      std::to_string(j.n_jammed), std::to_string(j.n_failed), finite_g(j.Z_J),
                      std::isfinite(j.Z_J_err) ? finite_g(j.Z_J_err) : "", finite_g(j.phi_J),
                      std::isfinite(j.phi_J_err) ? finite_g(j.phi_J_err) : ""});
    t.html.push_back({finite_g(j.P, 3), std::to_string(j.N),
                      std::to_string(j.n_jammed) + "/" + std::to_string(j.n_realizations),
                      std::to_string(j.n_failed), plus_minus(j.Z_J, j.Z_J_err),
                      plus_minus(j.phi_J, j.phi_J_err)});
  }
  return t;
}

Table zhat_fits_table(const CampaignAnalysis& a, const std::string& icol) {
  Table t;
  t.name = "zhat_fits";
  t.title = "Z - Z_J fits per state";
  t.caption =
      "The paper's Z(I, P) - Z_J(P, N) = A_Z (P<sup>-1/2</sup> I)<sup>alpha_Z</sup> per state, "
      "I = " +
      util::html_escape(icol) +
      ", usable points, weighted by 1/Z_err<sup>2</sup>; the errors include the shift of "
      "each parameter when Z_J moves by its error. The paper's hard-sphere limit: A_Z = "
      "-2.592, alpha_Z = 0.2861. The same columns as the <code>zhat_fits</code> view.";
  t.columns = {"P",        "N",    "Z_J",     "Z_J_err", "n_jamming",
               "n_points", "A_Z",  "A_Z_err", "alpha_Z", "alpha_Z_err",
               "R2",       "chi2", "x_min",   "x_max",   "message"};
  t.html_columns = {"P", "N", "Z_J", "points", "A_Z", "alpha_Z", "R2", "message"};
  for (const ZhatFit& z : a.zhat_fits) {
    auto v = [&z](double x) { return z.ok ? finite_g(x) : std::string(); };
    t.rows.push_back(
        {finite_g(z.P), std::to_string(z.N), std::isfinite(z.Z_J) ? finite_g(z.Z_J) : "",
         std::isfinite(z.Z_J_err) ? finite_g(z.Z_J_err) : "", std::to_string(z.n_jamming),
         std::to_string(z.n_points), v(z.fit.A), v(z.fit.A_err), v(z.fit.alpha), v(z.fit.alpha_err),
         v(z.fit.r2), v(z.fit.chi2_per_dof), z.n_points > 0 ? finite_g(z.x_min) : "",
         z.n_points > 0 ? finite_g(z.x_max) : "", z.message});
    t.html.push_back({finite_g(z.P, 3), std::to_string(z.N), plus_minus(z.Z_J, z.Z_J_err),
                      std::to_string(z.n_points),
                      z.ok ? plus_minus(z.fit.A, z.fit.A_err) : "&ndash;",
                      z.ok ? plus_minus(z.fit.alpha, z.fit.alpha_err) : "&ndash;",
                      z.ok ? finite_g(z.fit.r2, 4) : "&ndash;", util::html_escape(z.message)});
  }
  return t;
}

Table points_table(const CampaignAnalysis& a) {
  Table t;
  t.name = "points";
  t.title = "Points";
  t.caption =
      "One row per (P, N, mu_ext) of the <code>points</code> view: mean over the done "
      "realizations and its standard error.";
  t.columns = {"P",      "N",      "mu_ext",   "n_realizations", "n_done",
               "usable", "I",      "I_paper",  "I_fit",          "I_fit_err",
               "mu",     "mu_err", "phi",      "phi_err",        "Z",
               "Z_err",  "N1_P",   "N1_P_err", "N0_P",           "N0_P_err"};
  t.html_columns = {"P", "N", "mu_ext", "done", "usable", "I", "mu", "phi", "Z", "N1/P", "N0/P"};
  for (const auto& p : a.points) {
    t.rows.push_back({finite_g(p.fit.P),
                      std::to_string(p.fit.N),
                      finite_g(p.fit.mu_ext),
                      std::to_string(p.n_realizations),
                      std::to_string(p.n_done),
                      p.fit.usable ? "1" : "0",
                      finite_g(p.I_standard),
                      finite_g(p.I_paper),
                      finite_g(p.fit.I),
                      finite_g(p.fit.I_err),
                      finite_g(p.fit.mu),
                      finite_g(p.fit.mu_err),
                      finite_g(p.fit.phi),
                      finite_g(p.fit.phi_err),
                      finite_g(p.Z),
                      finite_g(p.Z_err),
                      finite_g(p.N1_P),
                      finite_g(p.N1_P_err),
                      finite_g(p.N0_P),
                      finite_g(p.N0_P_err)});
    t.html.push_back({finite_g(p.fit.P, 3), std::to_string(p.fit.N), finite_g(p.fit.mu_ext, 4),
                      std::to_string(p.n_done) + "/" + std::to_string(p.n_realizations),
                      p.fit.usable ? "yes" : "no", plus_minus(p.fit.I, p.fit.I_err),
                      plus_minus(p.fit.mu, p.fit.mu_err), plus_minus(p.fit.phi, p.fit.phi_err),
                      plus_minus(p.Z, p.Z_err), plus_minus(p.N1_P, p.N1_P_err),
                      plus_minus(p.N0_P, p.N0_P_err)});
  }
  t.show_html = a.points.size() <= 1000;
  return t;
}

Table targets_table(const std::vector<PlacementRecord>& targets) {
  Table t;
  t.name = "targets";
  t.title = "I targets and arrest boundaries";
  t.caption =
      "Placement (docs/placement.md; the <code>targets</code> view): each I target with the "
      "mu_ext found and the mean I of its realizations, each arrest boundary with its "
      "bracket [lo, hi].";
  t.columns = {"P",      "N", "kind",  "target", "I_convention", "tolerance", "status",
               "mu_ext", "I", "I_err", "lo",     "hi",           "probes",    "reason"};
  t.html_columns = {"P", "N", "target", "status", "mu_ext", "I", "probes", "reason"};
  auto opt = [](const std::optional<double>& v) { return v ? finite_g(*v) : std::string(); };
  for (const PlacementRecord& r : targets) {
    const std::string status = to_string(r.status);
    t.rows.push_back({finite_g(r.P), std::to_string(r.N), r.kind, finite_g(r.target),
                      r.I_convention, finite_g(r.tolerance), status, opt(r.mu_ext), opt(r.I),
                      opt(r.I_err), opt(r.lo), opt(r.hi), std::to_string(r.probes), r.reason});
    const bool boundary = r.kind == kArrestBoundaryKind;
    const double mu_ext = r.mu_ext.value_or(kNaN);
    t.html.push_back(
        {finite_g(r.P, 3), util::html_escape(std::to_string(r.N)),
         boundary ? "arrest boundary"
                  : util::html_escape(r.I_convention) + " I = " + finite_g(r.target, 3),
         util::html_escape(status),
         boundary ? plus_minus(mu_ext, 0) + " in [" + finite_g(r.lo.value_or(kNaN), 4) + ", " +
                        finite_g(r.hi.value_or(kNaN), 4) + "]"
                  : plus_minus(mu_ext, 0),
         boundary ? "&ndash;" : plus_minus(r.I.value_or(kNaN), r.I_err.value_or(kNaN)),
         util::html_escape(std::to_string(r.probes)), util::html_escape(r.reason)});
  }
  return t;
}

Table jobs_table(const std::vector<RunRow>& runs) {
  Table t;
  t.name = "jobs";
  t.title = "Jobs";
  t.caption = "The campaign's current jobs (the <code>runs</code> view).";
  t.columns = {"job_id",           "P",      "N",   "mu_ext", "realization", "status",
               "analysis_version", "reason", "kind"};
  for (const auto& r : runs)
    t.rows.push_back({r.job_id, finite_g(r.P), std::to_string(r.N), finite_g(r.mu_ext),
                      std::to_string(r.realization), r.status, r.analysis_version, r.reason,
                      r.kind});
  t.show_html = false;
  return t;
}
}  // namespace

std::string table_csv(const Table& t) {
  std::string out = csv_line(t.columns);
  for (const auto& r : t.rows) out += csv_line(r);
  return out;
}

std::string plus_minus(double v, double e) {
  if (!std::isfinite(v)) return "&ndash;";
  std::string s = finite_g(v, 4);
  if (std::isfinite(e) && e > 0) s += " &plusmn; " + finite_g(e, 2);
  return s;
}

std::vector<Table> report_tables(const ReportData& data, const AnalysisOptions& options) {
  const CampaignAnalysis& a = data.analysis;
  const std::string icol = i_column(options.convention);
  std::vector<Table> tables{fits_table(a, options, icol),   fit_agreement_table(a, options),
                            fluctuation_exponents_table(a), jamming_table(a),
                            zhat_fits_table(a, icol),       points_table(a)};
  if (!data.targets.empty()) tables.push_back(targets_table(data.targets));
  tables.push_back(jobs_table(data.runs));
  return tables;
}

}  // namespace rheo::analysis_detail

#include "analysis_commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <stdexcept>

#include "rheo/output_file.hpp"
#include "rheo/report.hpp"
#include "rheo/store.hpp"
#include "rheo/util/encode.hpp"
#include "rheo/util/utc_time.hpp"

namespace rheo::cli {
namespace {

std::unique_ptr<Store> open_read_only(const std::filesystem::path& db) {
  if (!std::filesystem::exists(db)) throw StoreError(db.string() + ": no such database");
  return Store::open(db, Store::Mode::read_only);
}

std::vector<std::string> selected_campaigns(const Store& store, const std::filesystem::path& db,
                                            const std::optional<std::string>& campaign) {
  auto names = store.campaign_names();
  if (campaign) {
    if (std::find(names.begin(), names.end(), *campaign) == names.end())
      throw std::invalid_argument(db.string() + ": no campaign named \"" + *campaign + "\"");
    return {*campaign};
  }
  if (names.empty()) throw std::runtime_error(db.string() + ": no campaign has been run");
  return names;
}

void print_agreement(const CampaignAnalysis& a, const std::string& variant) {
  bool any = false;
  for (const auto& g : a.agreement) {
    if (g.variant != variant || !g.test.ok) continue;
    any = true;
    std::cout << "pooled P < " << g.P_max << ": per-state " << g.parameter << ": " << g.test.message
              << '\n';
  }
  if (!any && a.options.fit.pooled_P_max)
    std::cout << "pooled P < " << *a.options.fit.pooled_P_max
              << ": fewer than 2 states with ok fits, no agreement test\n";
}

/// The jamming reference and Z - Z_J = A_Z (P^-1/2 I)^alpha_Z per state, when the campaign has
/// isotropic jobs.
void print_zhat(const CampaignAnalysis& a) {
  if (a.jamming.empty()) return;
  std::cout << "Z - Z_J = A_Z (P^-1/2 I)^alpha_Z (jamming reference from the isotropic jobs):\n";
  for (const ZhatFit& z : a.zhat_fits) {
    std::cout << "  P=" << z.P << " N=" << z.N << ": Z_J = " << z.Z_J;
    if (std::isfinite(z.Z_J_err)) std::cout << " +- " << z.Z_J_err;
    if (z.ok) {
      std::cout << ", A_Z = " << z.fit.A << " +- " << z.fit.A_err << ", alpha_Z = " << z.fit.alpha
                << " +- " << z.fit.alpha_err << " (" << z.n_points << " points)";
    }
    if (!z.message.empty()) std::cout << " [" << z.message << "]";
    std::cout << '\n';
  }
}

}  // namespace

/// Whether DB and its directory can be written (for its -wal and -shm).
static bool database_writable(const std::filesystem::path& db) {
  const std::filesystem::path dir = std::filesystem::absolute(db).parent_path();
  return ::access(db.c_str(), W_OK) == 0 && ::access(dir.c_str(), W_OK | X_OK) == 0;
}

int cmd_fit(const std::filesystem::path& db, const FitCommandOptions& options) {
  AnalysisOptions analysis = options.analysis;
  if (options.alpha_mu) analysis.fixed_alpha_mu = *options.alpha_mu;
  std::vector<CampaignAnalysis> results;
  bool store_fits = options.store;
  if (store_fits && std::filesystem::exists(db) && !database_writable(db)) {
    std::cerr << db.string() << ": read-only database: the fits are printed, not stored\n";
    store_fits = false;
  }
  {
    // A database from an older rheosweep is upgraded first (the analysis tables are new).
    if (store_fits) {
      if (!std::filesystem::exists(db)) throw StoreError(db.string() + ": no such database");
      Store::open(db, Store::Mode::read_write);
    }
    auto store = open_read_only(db);
    for (const auto& name : selected_campaigns(*store, db, options.campaign))
      results.push_back(analyse_campaign(*store, name, analysis));
  }
  const Format format = parse_format(options.format);
  if (format != Format::table && results.size() > 1)
    throw std::invalid_argument(db.string() + " has " + std::to_string(results.size()) +
                                " campaigns: choose one with --campaign NAME for " +
                                options.format + " output");
  const std::string variant = options.alpha_mu ? "fixed" : "free";
  for (const auto& a : results) {
    if (a.points.empty()) {
      std::cerr << "campaign \"" << a.campaign << "\": the points view is empty (nothing has run "
                << "yet?)\n";
    }
    if (results.size() > 1 && format == Format::table)
      std::cout << "campaign \"" << a.campaign << "\"\n";
    if (format == Format::table)
      std::cout << "I = " << i_column(analysis.convention) << " (" << to_string(analysis.convention)
                << " convention), fitted over " << analysis.fit.I_min << " < I < "
                << analysis.fit.I_max << '\n';
    std::cout << format_fits(options.alpha_mu ? a.fixed_fits : a.free_fits, format);
    if (format == Format::table) {
      print_agreement(a, variant);
      print_zhat(a);
    }
  }
  if (store_fits) {
    auto store = Store::open(db, Store::Mode::read_write);
    const std::string now = util::utc_now_ms();
    for (const auto& a : results) store_analysis(*store, a, now);
    if (format == Format::table)
      std::cerr << "stored in " << db.string()
                << " (views fits, fit_agreement, fluctuation_fits, zhat_fits)\n";
  }
  return 0;
}

int cmd_plot(const std::filesystem::path& db, const FitCommandOptions& options,
             const std::filesystem::path& out_prefix) {
  // The prefix's file name goes into the gnuplot script: refused before anything is opened.
  util::refuse_control_characters(out_prefix.string(), "--out");
  for (const char* ext : {".gp", ".dat", ".png"})
    refuse_database_output(out_prefix.string() + ext, db);
  auto store = open_read_only(db);
  std::vector<RheologyPoint> points;
  std::vector<StateFit> fits;
  AnalysisOptions analysis = options.analysis;
  if (options.alpha_mu) analysis.fixed_alpha_mu = *options.alpha_mu;
  for (const auto& name : selected_campaigns(*store, db, options.campaign)) {
    const auto a = analyse_campaign(*store, name, analysis);
    for (const auto& p : a.points) points.push_back(p.fit);
    const auto& f = options.alpha_mu ? a.fixed_fits : a.free_fits;
    fits.insert(fits.end(), f.begin(), f.end());
  }
  if (points.empty()) throw std::runtime_error(db.string() + ": the points view is empty");
  const auto files = write_rheology_plot(points, fits, out_prefix);
  std::cout << "wrote " << files.script.string() << " and " << files.data.string() << '\n';
  if (files.png) {
    std::cout << "wrote " << files.png->string() << '\n';
  } else if (!files.message.empty()) {
    std::cout << files.message << '\n';
  }
  return 0;
}

int cmd_report(const std::filesystem::path& db, const std::filesystem::path& out,
               const ReportCommandOptions& options) {
  ReportOptions r;
  r.db = db;
  r.out = out;
  r.campaign = options.fit.campaign;
  r.analysis = options.fit.analysis;
  if (options.fit.alpha_mu) r.analysis.fixed_alpha_mu = *options.fit.alpha_mu;
  r.series_jobs = options.series_jobs;
  const ReportSummary s = write_report(r);
  for (const auto& w : s.warnings) std::cerr << "warning: " << w << '\n';
  std::cout << "report of campaign \"" << s.campaign << "\": " << s.figures << " figures, "
            << s.tables << " tables";
  if (s.open_jobs > 0) std::cout << " (" << s.open_jobs << " jobs still open)";
  std::cout << "\n" << s.index.string() << '\n';
  return s.failed_figures.empty() ? 0 : 1;  // everything else is written
}

}  // namespace rheo::cli

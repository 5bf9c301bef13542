// rheosweep: the command line (docs/cli.md). Parses arguments, calls the core library and maps
// errors to exit codes: 0 success, 1 runtime failure, 2 bad input (usage, invalid campaign).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "analysis_commands.hpp"
#include "rheo/campaign.hpp"
#include "rheo/output_file.hpp"
#include "rheo/reanalyze.hpp"
#include "rheo/runner.hpp"
#include "rheo/store.hpp"
#include "rheo/version.hpp"
#include "status_view.hpp"
#include "table.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kExitSuccess = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitBadInput = 2;

constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success; 1 runtime failure (database in use or unusable, a job failed, a\n"
    "query refused); 2 bad input (usage, invalid campaign); 130/143/129 `run` stopped by\n"
    "SIGINT/SIGTERM/SIGHUP (the sweep resumes with the same command).";

/// Bad input (exit 2) found by the CLI itself.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string mu_list(const std::vector<double>& mus) {
  std::string out;
  for (double m : mus) out += (out.empty() ? "" : ",") + fmt_g(m);
  return out;
}

// --- validate / plan -------------------------------------------------------------------------

int cmd_validate(const fs::path& file) {
  const auto campaign = rheo::load_campaign(file);
  std::cout << file.string() << ": valid campaign \"" << campaign.name
            << "\": " << campaign.states.size() << " states, " << campaign.jobs.size()
            << " simulations\n";
  return kExitSuccess;
}

int cmd_plan(const fs::path& file, const std::optional<fs::path>& db, bool as_json) {
  const auto campaign = rheo::load_campaign(file);
  json summary = rheo::plan_summary(campaign);

  // Relative to a database: opened read-only, never created.
  if (db) {
    std::map<std::string, std::size_t> kinds{
        {"new", 0}, {"finished", 0}, {"rerun", 0}, {"resume", 0}};
    if (fs::exists(*db)) {
      auto store = rheo::Store::open(*db, rheo::Store::Mode::read_only);
      for (const auto& e : store->plan(campaign)) {
        switch (e.kind) {
          case rheo::PlanEntry::Kind::new_job:
            ++kinds["new"];
            break;
          case rheo::PlanEntry::Kind::finished:
            ++kinds["finished"];
            break;
          case rheo::PlanEntry::Kind::rerun:
            ++kinds["rerun"];
            break;
          case rheo::PlanEntry::Kind::resume:
            ++kinds["resume"];
            break;
        }
      }
    } else {
      kinds["new"] = campaign.jobs.size();
    }
    summary["db"] = {{"file", db->string()},
                     {"new", kinds["new"]},
                     {"finished", kinds["finished"]},
                     {"rerun", kinds["rerun"]},
                     {"resume", kinds["resume"]},
                     {"to_run", kinds["new"] + kinds["rerun"] + kinds["resume"]}};
  }

  if (as_json) {
    std::cout << summary.dump(2) << '\n';
    return kExitSuccess;
  }

  rheo::cli::Table table({"state", "P", "N", "mu_ext", "ranks", "max_steps", "jobs", "cost"});
  for (const auto& s : summary["states"]) {
    table.add({std::to_string(s["index"].get<std::size_t>()), fmt_g(s["P"].get<double>()),
               std::to_string(s["N"].get<std::int64_t>()),
               mu_list(s["mu_ext"].get<std::vector<double>>()),
               std::to_string(s["mpi_ranks"].get<int>()),
               std::to_string(s["max_steps"].get<std::int64_t>()),
               std::to_string(s["jobs"].get<std::size_t>()), fmt_g(s["cost"].get<double>())});
  }
  std::cout << "campaign \"" << campaign.name << "\" (" << file.string() << ")\n";
  table.print(std::cout);
  const double core_hours = summary["core_hours_upper_bound"].get<double>();
  char hours[48];
  if (core_hours >= 1.0) {
    std::snprintf(hours, sizeof hours, "%.1f core-hours", core_hours);
  } else {
    std::snprintf(hours, sizeof hours, "%.1f core-minutes", core_hours * 60.0);
  }
  std::cout << campaign.states.size() << " states, " << campaign.realizations << " realization"
            << (campaign.realizations == 1 ? "" : "s") << ": " << campaign.jobs.size()
            << " simulations; estimated cost " << fmt_g(summary["total_cost"].get<double>())
            << " particle-steps (at most " << hours << ")\n";
  if (db) {
    const json& d = summary["db"];
    std::cout << "against " << db->string() << ": " << d["new"] << " new, " << d["finished"]
              << " finished, " << d["rerun"] << " to re-run (failed), " << d["resume"]
              << " to resume; `run` would start " << d["to_run"] << '\n';
  }
  return kExitSuccess;
}

// --- reanalyze --------------------------------------------------------------------------------

int cmd_reanalyze(const fs::path& db, const std::optional<std::string>& campaign) {
  if (!fs::exists(db)) throw rheo::StoreError(db.string() + ": no such database");
  auto store = rheo::Store::open(db, rheo::Store::Mode::read_write);
  const rheo::ReanalysisSummary summary = rheo::reanalyze(*store, campaign, false);
  std::cout << "reanalyzed " << summary.results << " result" << (summary.results == 1 ? "" : "s")
            << " with analysis version " << rheo::kAnalysisVersion;
  for (const auto& [status, count] : summary.by_status) std::cout << ", " << count << ' ' << status;
  std::cout << "; " << summary.status_changed << " changed classification\n";
  for (const auto& line : summary.changes) std::cout << "  " << line << '\n';
  return kExitSuccess;
}

// --- status / query / export ------------------------------------------------------------------

std::unique_ptr<rheo::Store> open_existing(const fs::path& db) {
  if (!fs::exists(db)) throw rheo::StoreError(db.string() + ": no such database");
  return rheo::Store::open(db, rheo::Store::Mode::read_only);
}

int cmd_status(const fs::path& db, bool as_json) {
  const rheo::StatusSummary summary = open_existing(db)->status();
  if (as_json) {
    std::cout << rheo::cli::status_to_json(summary).dump(2) << '\n';
  } else {
    rheo::cli::print_status(summary, db.string(), std::cout);
  }
  return kExitSuccess;
}

/// --max-rows and --timeout of query and export.
struct ReadBounds {
  std::int64_t max_rows = 0;
  double timeout_s = 0;
  rheo::Store::ReadLimits limits() const {
    return {max_rows, std::chrono::milliseconds(static_cast<std::int64_t>(timeout_s * 1000.0))};
  }
};

int cmd_query(const fs::path& db, const std::string& sql, const std::string& format,
              const ReadBounds& bounds) {
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  const auto result = store->query(sql);
  if (format == "csv") {
    std::cout << rheo::format_rows(result, rheo::ExportFormat::csv);
  } else if (format == "json") {
    std::cout << rheo::format_rows(result, rheo::ExportFormat::json) << '\n';
  } else {
    rheo::cli::Table table(result.columns);
    for (const auto& row : result.rows) {
      std::vector<std::string> cells;
      for (const auto& cell : row) {
        if (cell.is_null()) {
          cells.emplace_back("NULL");
        } else if (cell.is_string()) {
          cells.push_back(cell.get<std::string>());
        } else if (cell.is_number_float()) {
          cells.push_back(fmt_g(cell.get<double>()));
        } else {
          cells.push_back(cell.dump());
        }
      }
      table.add(cells);
    }
    table.print(std::cout);
    std::cout << "(" << result.rows.size() << " row" << (result.rows.size() == 1 ? "" : "s")
              << ")\n";
  }
  return kExitSuccess;
}

int cmd_export(const fs::path& db, const std::string& format, const std::optional<fs::path>& out,
               const std::string& view, const ReadBounds& bounds) {
  if (out) rheo::refuse_database_output(*out, db);  // before anything is opened or written
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  const std::string text = store->export_table(
      view, format == "csv" ? rheo::ExportFormat::csv : rheo::ExportFormat::json);
  if (out) {
    rheo::write_output_file(*out, format == "json" ? text + '\n' : text);
  } else {
    std::cout << text;
    if (format == "json") std::cout << '\n';
  }
  return kExitSuccess;
}

void setup_logging() {
  auto logger = spdlog::stderr_color_mt("rheosweep");
  logger->set_pattern(::isatty(STDERR_FILENO) ? "%^%l%$: %v" : "%Y-%m-%d %H:%M:%S %l: %v");
  spdlog::set_default_logger(logger);
}

}  // namespace

/// Parses the arguments and runs one command; returns its exit code.
static int run_command_line(int argc, char** argv) {
  CLI::App app{"rheosweep " + std::string(rheo::rheosweep_version()) +
               ": campaigns of stress-controlled DEM shear simulations (LAMMPS), run and "
               "recorded in SQLite"};
  app.footer(kExitCodesHelp);
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(rheo::rheosweep_version()));

  std::string campaign_file;
  std::optional<std::string> db_opt;
  std::string db;
  bool as_json = false;

  auto* validate = app.add_subcommand("validate", "check a campaign file; print what is wrong");
  validate->add_option("CAMPAIGN", campaign_file, "campaign JSON file")->required();

  auto* plan = app.add_subcommand("plan",
                                  "states, jobs and estimated cost; with --db what `run` "
                                  "would do (new, finished, to re-run). No side effects");
  plan->add_option("CAMPAIGN", campaign_file, "campaign JSON file")->required();
  plan->add_option("--db", db_opt, "compare with this database (opened read-only)");
  plan->add_flag("--json", as_json, "machine-readable output");

  rheo::RunOptions run_options;
  std::optional<std::string> worker;
  std::optional<int> timeout_s;
  double kill_grace_s = 30;
  auto* run = app.add_subcommand(
      "run", "run every job of the campaign that has no result yet; resumes after any stop");
  run->add_option("CAMPAIGN", campaign_file, "campaign JSON file")->required();
  run->add_option("--db", db,
                  "SQLite database (created if absent); job directories go to "
                  "<db>.jobs/<job_id>/")
      ->required();
  run->add_option("-j,--jobs", run_options.cores,
                  "cores to use (a job's MPI ranks count); default: all cores")
      ->check(CLI::PositiveNumber);
  run->add_option("--backend", run_options.backend, "where workers run")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->default_val("local");
  run->add_option("--worker", worker,
                  "worker executable (default: $RHEOSWEEP_WORKER, rheosweep-worker next to "
                  "rheosweep, then PATH)");
  run->add_option("--max-attempts", run_options.max_attempts,
                  "attempts per job in this run for transient failures (crash, lost worker); "
                  "default: the campaign's backend.local.max_attempts, else 3")
      ->check(CLI::Range(1, 1000));
  run->add_option("--timeout", timeout_s,
                  "per-job wall-clock limit in seconds (SIGTERM, checkpoint, job failed); "
                  "default: the campaign's backend.local.job_timeout_s, else none")
      ->check(CLI::Range(1, 366 * 86400));
  run->add_option("--kill-grace", kill_grace_s,
                  "seconds between SIGTERM and SIGKILL when stopping a worker")
      ->check(CLI::Range(0.0, 86400.0))
      ->default_val(30);

  std::optional<double> retry_delay_s;
  run->add_option("--retry-delay", retry_delay_s,
                  "seconds before the first retry of a transient failure (doubles each time); "
                  "default: the campaign's backend.local.retry_backoff_s, else 2")
      ->check(CLI::Range(0.0, 3600.0));

  auto* status = app.add_subcommand("status", "progress per state and each failure's reason");
  status->add_option("--db", db, "SQLite database")->required();
  status->add_flag("--json", as_json, "machine-readable output");

  std::string sql, query_format = "table";
  auto* query = app.add_subcommand("query",
                                   "run SQL on the database, read-only (writes are "
                                   "refused); views: runs, points");
  query->add_option("--db", db, "SQLite database")->required();
  query->add_option("SQL", sql, "one SQL statement, e.g. \"SELECT * FROM points\"")->required();
  query->add_option("--format", query_format, "output format")
      ->check(CLI::IsMember({"table", "csv", "json"}))
      ->default_val("table");

  ReadBounds query_bounds, export_bounds;
  query
      ->add_option("--max-rows", query_bounds.max_rows,
                   "refuse a result of more rows (0: no bound); nothing is printed then")
      ->check(CLI::NonNegativeNumber)
      ->default_val(1000000);
  query
      ->add_option("--timeout", query_bounds.timeout_s,
                   "stop a query running longer, in seconds (0: no limit)")
      ->check(CLI::Range(0.0, 86400.0))
      ->default_val(600);

  std::string export_format, view = "runs";
  std::optional<std::string> out;
  auto* exp = app.add_subcommand("export", "write the runs or points view as CSV or JSON");
  exp->add_option("--db", db, "SQLite database")->required();
  exp->add_option("--format", export_format, "csv or json")
      ->check(CLI::IsMember({"csv", "json"}))
      ->required();
  exp->add_option("--out", out, "output file (default: stdout)");
  exp->add_option("--view", view, "which view")
      ->check(CLI::IsMember({"runs", "points"}))
      ->default_val("runs");
  exp->add_option("--max-rows", export_bounds.max_rows,
                  "refuse an export of more rows (0: no bound, the default)")
      ->check(CLI::NonNegativeNumber)
      ->default_val(0);
  exp->add_option("--timeout", export_bounds.timeout_s,
                  "stop an export running longer, in seconds (0: no limit)")
      ->check(CLI::Range(0.0, 86400.0))
      ->default_val(600);

  rheo::cli::FitCommandOptions fit_options;
  std::optional<double> alpha_mu, split_I;
  std::optional<std::string> fit_campaign;
  std::string i_convention = "paper";
  auto add_fit_options = [&](CLI::App* cmd) {
    cmd->add_option("--db", db, "SQLite database")->required();
    cmd->add_option("--I-convention", i_convention,
                    "paper: fit I_paper = I/4 (the paper's formula and window); standard: I")
        ->check(CLI::IsMember({"paper", "standard"}))
        ->default_val("paper");
    cmd->add_option("--I-min", fit_options.analysis.fit.I_min, "smallest inertial number fitted")
        ->default_val(6e-3);
    cmd->add_option("--I-max", fit_options.analysis.fit.I_max, "largest inertial number fitted")
        ->default_val(6e-2);
    cmd->add_option("--alpha-mu", alpha_mu,
                    "show the fits with the mu(I) exponent fixed (DeGiuli et al.: 0.35)");
    cmd->add_option("--split-I", split_I,
                    "fluctuation scaling: also fit below and above this inertial number");
    cmd->add_option("--campaign", fit_campaign, "only this campaign's points");
    cmd->add_flag("--include-unusable", fit_options.analysis.fit.include_unusable,
                  "also fit points with an arrested or non-simple-shear realization");
  };
  auto* fit = app.add_subcommand(
      "fit",
      "power-law fits mu(I) = mu_c + A I^alpha and phi(I) = phi_c - B I^beta per (P, N), "
      "pooled fit, fluctuation scaling; stored in the database (views fits, fluctuation_fits)");
  add_fit_options(fit);
  fit->add_option("--format", fit_options.format, "output format")
      ->check(CLI::IsMember({"table", "csv", "json"}))
      ->default_val("table");
  std::optional<std::string> reanalyze_campaign;
  auto* reanalyze = app.add_subcommand(
      "reanalyze",
      "recompute every finished job's statistics and classification from its stored series with "
      "the current analysis (no simulation reruns); upgrades an older database");
  reanalyze->add_option("--db", db, "SQLite database")->required();
  reanalyze->add_option("--campaign", reanalyze_campaign, "only this campaign's jobs");
  bool no_store = false;
  fit->add_flag("--no-store", no_store, "print only; do not write the fits into the database");
  std::string plot_prefix;
  auto* plot = app.add_subcommand(
      "plot", "mu(I) and phi(I) with their fits: PREFIX.gp, PREFIX.dat and PREFIX.png (gnuplot)");
  add_fit_options(plot);
  plot->add_option("--out", plot_prefix, "output prefix, e.g. figures/rheology")->required();
  rheo::cli::ReportCommandOptions report_options;
  std::string report_dir;
  auto* report = app.add_subcommand(
      "report", "static report folder: index.html, figures (SVG, PNG), tables (CSV); read-only");
  add_fit_options(report);
  report->add_option("--out", report_dir, "output folder (created)")->required();
  report->add_option("--series", report_options.series_jobs,
                     "job id whose time series to draw (repeatable; default: a few chosen)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitSuccess : kExitBadInput;
  }

  try {
    if (*validate) return cmd_validate(campaign_file);
    if (*plan) {
      std::optional<fs::path> plan_db;
      if (db_opt) plan_db = *db_opt;
      return cmd_plan(campaign_file, plan_db, as_json);
    }
    if (*run) {
      run_options.campaign_file = campaign_file;
      run_options.db = db;
      std::optional<fs::path> worker_path;
      if (worker) worker_path = *worker;
      run_options.worker_command = {rheo::find_worker(worker_path).string()};
      if (timeout_s) run_options.timeout = std::chrono::seconds(*timeout_s);
      run_options.kill_grace =
          std::chrono::milliseconds(static_cast<std::int64_t>(kill_grace_s * 1000.0));
      if (retry_delay_s) {
        run_options.backoff_initial =
            std::chrono::milliseconds(static_cast<std::int64_t>(*retry_delay_s * 1000.0));
      }
      return rheo::run_campaign(run_options);
    }
    if (*fit || *plot || *report) {
      fit_options.alpha_mu = alpha_mu;
      fit_options.campaign = fit_campaign;
      fit_options.store = !no_store;
      fit_options.analysis.fluctuations.split_I = split_I;
      fit_options.analysis.fluctuations.include_unusable =
          fit_options.analysis.fit.include_unusable;
      try {
        fit_options.analysis.convention = rheo::parse_i_convention(i_convention);
        if (*fit) return rheo::cli::cmd_fit(db, fit_options);
        if (*plot) return rheo::cli::cmd_plot(db, fit_options, plot_prefix);
        report_options.fit = fit_options;
        return rheo::cli::cmd_report(db, report_dir, report_options);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    if (*reanalyze) return cmd_reanalyze(db, reanalyze_campaign);
    if (*status) return cmd_status(db, as_json);
    if (*query) return cmd_query(db, sql, query_format, query_bounds);
    if (*exp) {
      std::optional<fs::path> out_path;
      if (out) out_path = *out;
      return cmd_export(db, export_format, out_path, view, export_bounds);
    }
  } catch (const rheo::CampaignError& e) {
    std::cerr << e.what() << '\n';
    return kExitBadInput;
  } catch (const rheo::OutputRefused& e) {
    std::cerr << "rheosweep: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const UsageError& e) {
    std::cerr << "rheosweep: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitRuntime;
  }
  return kExitBadInput;
}

int main(int argc, char** argv) {
  setup_logging();
  const int code = run_command_line(argc, argv);
  // What the command printed must have reached stdout: `export > /dev/full` is a failure.
  try {
    rheo::flush_stdout_or_throw();
  } catch (const rheo::OutputError& e) {
    spdlog::error("{}", e.what());
    return code == kExitSuccess ? kExitRuntime : code;
  }
  return code;
}

// rheosweep: the command line (docs/cli.md). Assembles the CLI11 app, dispatches to the command
// (<name>_command.cpp, analysis_commands.cpp) and maps errors to exit codes: 0 success,
// 1 runtime failure, 2 bad input (usage, invalid campaign).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include "analysis_commands.hpp"
#include "commands.hpp"
#include "exit_codes.hpp"
#include "logging.hpp"
#include "rheo/campaign.hpp"
#include "rheo/output_file.hpp"
#include "rheo/util/heap.hpp"
#include "rheo/version.hpp"

namespace fs = std::filesystem;

namespace {

using namespace rheo::cli;

constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success; 1 runtime failure (database in use or unusable, a job failed, a\n"
    "query refused); 2 bad input (usage, invalid campaign); 130/143/129 `run` stopped by\n"
    "SIGINT/SIGTERM/SIGHUP (the sweep resumes with the same command).";

/// Parses the arguments and runs one command; returns its exit code.
int run_command_line(int argc, char** argv) {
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

  rheo::cli::RunCommandOptions run_command;
  rheo::RunOptions& run_options = run_command.run;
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
  run->add_option("--worker", run_command.worker,
                  "worker executable (default: $RHEOSWEEP_WORKER, rheosweep-worker next to "
                  "rheosweep, then PATH)");
  run->add_option("--max-attempts", run_options.max_attempts,
                  "attempts per job in this run for transient failures (crash, lost worker); "
                  "default: the campaign's backend.local.max_attempts, else 3")
      ->check(CLI::Range(1, 1000));
  run->add_option("--timeout", run_command.timeout_s,
                  "per-job wall-clock limit in seconds (SIGTERM, checkpoint, job failed); "
                  "default: the campaign's backend.local.job_timeout_s, else none")
      ->check(CLI::Range(1, 366 * 86400));
  run->add_option("--kill-grace", run_command.kill_grace_s,
                  "seconds between SIGTERM and SIGKILL when stopping a worker")
      ->check(CLI::Range(0.0, 86400.0))
      ->default_val(30);

  run->add_option("--retry-delay", run_command.retry_delay_s,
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

  rheo::cli::ReadBounds query_bounds, export_bounds;
  query
      ->add_option("--max-rows", query_bounds.max_rows,
                   "stop at a result of more rows, exit 1 (0: no bound); the table format prints "
                   "nothing then, csv and json (streamed) stop after that many rows")
      ->check(CLI::NonNegativeNumber)
      ->default_val(1000000);
  query
      ->add_option("--timeout", query_bounds.timeout_s,
                   "stop a query running longer, in seconds (0: no limit)")
      ->check(CLI::Range(0.0, 86400.0))
      ->default_val(600);

  std::string export_format, view = "runs";
  std::optional<std::string> out;
  rheo::Store::ExportFilter export_filter;
  auto* exp = app.add_subcommand(
      "export", "write the runs or points view, or the time series (samples), as CSV or JSON");
  exp->add_option("--db", db, "SQLite database")->required();
  exp->add_option("--format", export_format, "csv or json")
      ->check(CLI::IsMember({"csv", "json"}))
      ->required();
  exp->add_option("--out", out, "output file (default: stdout)");
  exp->add_option("--view", view, "which view")
      ->check(CLI::IsMember({"runs", "points", "samples"}))
      ->default_val("runs");
  exp->add_option("--job", export_filter.job_id, "only this job's rows (runs, samples)");
  exp->add_option("--campaign", export_filter.campaign,
                  "only the rows of the jobs linked to this campaign");
  exp->add_option("--max-rows", export_bounds.max_rows,
                  "stop an export of more rows, exit 1 (0: no bound, the default); --out is then "
                  "left as it was")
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
    if (*run) return cmd_run(campaign_file, db, std::move(run_command));
    if (*fit || *plot || *report) {
      fit_options.alpha_mu = alpha_mu;
      fit_options.campaign = fit_campaign;
      fit_options.store = !no_store;
      fit_options.analysis.fluctuations.split_I = split_I;
      fit_options.analysis.fluctuations.include_unusable =
          fit_options.analysis.fit.include_unusable;
      try {
        fit_options.analysis.convention = rheo::parse_i_convention(i_convention);
        if (*fit) return cmd_fit(db, fit_options);
        if (*plot) return cmd_plot(db, fit_options, plot_prefix);
        report_options.fit = fit_options;
        return cmd_report(db, report_dir, report_options);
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
      return cmd_export(db, export_format, out_path, view, export_filter, export_bounds);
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

}  // namespace

int main(int argc, char** argv) try {
  // Past `ulimit -f` a write fails with EFBIG and its message says so ("File too large"),
  // instead of SIGXFSZ killing the process without a word (workers get the default back).
  std::signal(SIGXFSZ, SIG_IGN);
  rheo::util::keep_freed_heap_memory();  // a refusal only costs speed
  rheo::cli::setup_logging();
  const int code = run_command_line(argc, argv);
  // What the command printed must have reached stdout: `export > /dev/full` is a failure.
  try {
    rheo::flush_stdout_or_throw();
  } catch (const rheo::OutputError& e) {
    spdlog::error("{}", e.what());
    return code == kExitSuccess ? kExitRuntime : code;
  }
  return code;
} catch (const std::exception& e) {  // run_command_line reports its own; this is what is left
  std::fprintf(stderr, "rheosweep: %s\n", e.what());
  return kExitRuntime;
} catch (...) {
  std::fprintf(stderr, "rheosweep: unexpected exception\n");
  return kExitRuntime;
}

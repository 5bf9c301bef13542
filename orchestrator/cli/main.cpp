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
    "query refused); 2 bad input (usage, invalid campaign); 130/143 `run` stopped by\n"
    "SIGINT/SIGTERM (the sweep resumes with the same command).";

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

int cmd_query(const fs::path& db, const std::string& sql, const std::string& format) {
  auto store = open_existing(db);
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
               const std::string& view) {
  auto store = open_existing(db);
  const std::string text = store->export_table(
      view, format == "csv" ? rheo::ExportFormat::csv : rheo::ExportFormat::json);
  if (out) {
    std::ofstream file(*out, std::ios::trunc);
    if (!file) throw rheo::RunError(out->string() + ": cannot write");
    file << text;
    if (format == "json") file << '\n';
    file.close();
    if (!file) throw rheo::RunError(out->string() + ": write failed");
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

int main(int argc, char** argv) {
  setup_logging();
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
      ->check(CLI::PositiveNumber);
  run->add_option("--timeout", timeout_s,
                  "per-job wall-clock limit in seconds (SIGTERM, checkpoint, job failed); "
                  "default: the campaign's backend.local.job_timeout_s, else none")
      ->check(CLI::PositiveNumber);
  run->add_option("--kill-grace", kill_grace_s,
                  "seconds between SIGTERM and SIGKILL when stopping a worker")
      ->check(CLI::NonNegativeNumber)
      ->default_val(30);

  std::optional<double> retry_delay_s;
  run->add_option("--retry-delay", retry_delay_s,
                  "seconds before the first retry of a transient failure (doubles each time); "
                  "default: the campaign's backend.local.retry_backoff_s, else 2")
      ->check(CLI::NonNegativeNumber);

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

  rheo::cli::FitCommandOptions fit_options;
  std::optional<double> alpha_mu;
  std::optional<std::string> fit_campaign;
  auto add_fit_options = [&](CLI::App* cmd) {
    cmd->add_option("--db", db, "SQLite database")->required();
    cmd->add_option("--I-min", fit_options.fit.I_min, "smallest inertial number fitted")
        ->default_val(6e-3);
    cmd->add_option("--I-max", fit_options.fit.I_max, "largest inertial number fitted")
        ->default_val(6e-2);
    cmd->add_option("--alpha-mu", alpha_mu, "fix the mu(I) exponent (DeGiuli et al.: 0.35)");
    cmd->add_option("--campaign", fit_campaign, "only this campaign's points");
    cmd->add_flag("--include-unusable", fit_options.fit.include_unusable,
                  "also fit points with an arrested or non-simple-shear realization");
  };
  auto* fit = app.add_subcommand(
      "fit", "power-law fits mu(I) = mu_c + A I^alpha and phi(I) = phi_c - B I^beta per (P, N)");
  add_fit_options(fit);
  fit->add_option("--format", fit_options.format, "output format")
      ->check(CLI::IsMember({"table", "csv", "json"}))
      ->default_val("table");
  std::string plot_prefix;
  auto* plot = app.add_subcommand(
      "plot", "mu(I) and phi(I) with their fits: PREFIX.gp, PREFIX.dat and PREFIX.png (gnuplot)");
  add_fit_options(plot);
  plot->add_option("--out", plot_prefix, "output prefix, e.g. figures/rheology")->required();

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
    if (*fit || *plot) {
      fit_options.fit.fixed_alpha_mu = alpha_mu;
      fit_options.campaign = fit_campaign;
      try {
        return *fit ? rheo::cli::cmd_fit(db, fit_options)
                    : rheo::cli::cmd_plot(db, fit_options, plot_prefix);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    if (*status) return cmd_status(db, as_json);
    if (*query) return cmd_query(db, sql, query_format);
    if (*exp) {
      std::optional<fs::path> out_path;
      if (out) out_path = *out;
      return cmd_export(db, export_format, out_path, view);
    }
  } catch (const rheo::CampaignError& e) {
    std::cerr << e.what() << '\n';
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

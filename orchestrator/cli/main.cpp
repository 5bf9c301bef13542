// rheosweep: the command line (docs/cli.md). Parses arguments, calls the core library and maps
// errors to exit codes: 0 success, 1 runtime failure, 2 bad input (usage, invalid campaign).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "analysis_commands.hpp"
#include "rheo/campaign.hpp"
#include "rheo/cost_model.hpp"
#include "rheo/local_executor.hpp"
#include "rheo/output_file.hpp"
#include "rheo/reanalyze.hpp"
#include "rheo/runner.hpp"
#include "rheo/store.hpp"
#include "rheo/util/encode.hpp"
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

/// The campaign's runnable jobs in the database, counted per point.
std::vector<rheo::RemainingJob> runnable_in_store(const rheo::Store& store, std::int64_t id) {
  std::vector<rheo::RemainingJob> jobs;
  for (const auto& point : store.runnable_points(id)) jobs.push_back(rheo::remaining_job(point));
  return jobs;
}

/// The cost model's estimate of what is left: remaining jobs, placed runs to come, core time
/// and an ETA on this machine's cores (docs/placement.md, "Cost model").
/// STORE may be null (no database: the built-in speed, max_steps for every run).
json remaining_cost(const rheo::Campaign& campaign, const rheo::Store* store,
                    std::optional<std::int64_t> campaign_id,
                    const std::vector<rheo::RemainingJob>& runnable) {
  const bool known = store != nullptr && campaign_id.has_value();
  const rheo::CostModel model(known ? store->cost_samples(*campaign_id)
                                    : std::vector<rheo::CostSample>{});
  const auto placements =
      known ? store->placements(*campaign_id) : std::vector<rheo::PlacementRecord>{};
  const rheo::CostEstimate estimate =
      rheo::estimate_remaining(campaign, model, runnable, placements);
  const int cores = rheo::hardware_cores();
  return {{"jobs", estimate.jobs},
          {"placement_runs", estimate.placement_runs},
          {"particle_steps", estimate.particle_steps},
          {"core_hours", estimate.core_seconds / 3600.0},
          {"core_hours_upper_bound", estimate.upper_bound_core_seconds / 3600.0},
          {"particle_steps_per_core_second", model.particle_steps_per_core_second()},
          {"calibration_runs", model.calibration_runs()},
          {"cores", cores},
          {"eta_hours", estimate.core_seconds / 3600.0 / std::max(1, cores)}};
}

void print_remaining(const json& r) {
  const double eta_h = r["eta_hours"].get<double>();
  char eta[48];
  if (eta_h >= 1.0) {
    std::snprintf(eta, sizeof eta, "%.1f h", eta_h);
  } else if (eta_h * 60.0 < 1.0) {
    std::snprintf(eta, sizeof eta, "under 1 min");
  } else {
    std::snprintf(eta, sizeof eta, "%.0f min", std::ceil(eta_h * 60.0));
  }
  const auto calibrated = r["calibration_runs"].get<std::size_t>();
  std::cout << "remaining: " << r["jobs"].get<std::size_t>() << " jobs";
  if (r["placement_runs"].get<double>() > 0) {
    std::cout << " + about " << fmt_g(r["placement_runs"].get<double>()) << " placed runs";
  }
  std::cout << ", about " << rheo::format_core_time(r["core_hours"].get<double>() * 3600.0)
            << " (at most "
            << rheo::format_core_time(r["core_hours_upper_bound"].get<double>() * 3600.0)
            << "), ETA " << eta << " on " << r["cores"].get<int>() << " cores; "
            << fmt_g(r["particle_steps_per_core_second"].get<double>())
            << " particle-steps per core-second "
            << (calibrated > 0 ? "from " + std::to_string(calibrated) + " finished runs"
                               : std::string("(default: no finished run yet)"))
            << '\n';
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
      const auto id = store->campaign_id(campaign.name);
      // What run would run: the runnable jobs linked to the campaign (those of the file and
      // those placement made earlier), counted per point, and the jobs of the file that are not
      // among them (new, to re-run, or linked elsewhere).
      std::vector<rheo::RemainingJob> to_run;
      if (id) to_run = runnable_in_store(*store, *id);
      const auto entries = store->plan(campaign);
      for (std::size_t k = 0; k < entries.size(); ++k) {
        const rheo::PlanEntry& e = entries[k];
        if (e.kind == rheo::PlanEntry::Kind::finished) continue;
        const bool counted = e.linked && (e.status == rheo::JobStatus::pending ||
                                          e.status == rheo::JobStatus::running);
        if (!counted) to_run.push_back(rheo::remaining_job(campaign.jobs[k]));
      }
      summary["remaining"] = remaining_cost(campaign, store.get(), id, to_run);
      for (const auto& e : entries) {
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

  if (!summary.contains("remaining")) {
    std::vector<rheo::RemainingJob> to_run;
    to_run.reserve(campaign.jobs.size());
    for (const auto& job : campaign.jobs) to_run.push_back(rheo::remaining_job(job));
    summary["remaining"] = remaining_cost(campaign, nullptr, std::nullopt, to_run);
  }

  if (as_json) {
    std::cout << summary.dump(2) << '\n';
    return kExitSuccess;
  }

  const bool any_placement = summary["expected_placement_runs"].get<int>() > 0;
  std::vector<std::string> header{"state", "P",         "N",    "mu_ext",
                                  "ranks", "max_steps", "jobs", "cost"};
  if (any_placement) {
    header.insert(header.begin() + 4, "placement");
    header.emplace_back("placed_runs");
  }
  rheo::cli::Table table(header);
  for (const auto& s : summary["states"]) {
    const auto mus = s["mu_ext"].get<std::vector<double>>();
    std::vector<std::string> row{std::to_string(s["index"].get<std::size_t>()),
                                 fmt_g(s["P"].get<double>()),
                                 std::to_string(s["N"].get<std::int64_t>()),
                                 mus.empty() ? "-" : mu_list(mus),
                                 std::to_string(s["mpi_ranks"].get<int>()),
                                 std::to_string(s["max_steps"].get<std::int64_t>()),
                                 std::to_string(s["jobs"].get<std::size_t>()),
                                 fmt_g(s["cost"].get<double>())};
    if (any_placement) {
      std::string placement;
      const auto targets = s["I_target"].get<std::vector<double>>();
      if (!targets.empty()) {
        placement = std::string(s["I_convention"] == "paper" ? "I_paper" : "I") + " " +
                    mu_list(targets) + " +-" + fmt_g(100 * s["I_tolerance"].get<double>()) + "%";
      }
      if (!s["arrest_boundary"].is_null()) {
        placement += std::string(placement.empty() ? "" : "; ") + "arrest +-" +
                     fmt_g(s["arrest_boundary"]["tolerance"].get<double>());
      }
      row.insert(row.begin() + 4, placement.empty() ? "-" : placement);
      row.push_back("~" + std::to_string(s["expected_placement_runs"].get<int>()));
    }
    table.add(row);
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
            << " simulations";
  if (any_placement) {
    std::cout << " + about " << summary["expected_placement_runs"].get<int>()
              << " placed by I_target / arrest_boundary (3 probes per target)";
  }
  std::cout << "; estimated cost "
            << fmt_g(summary["total_cost"].get<double>() + summary["placement_cost"].get<double>())
            << " particle-steps (at most " << hours << ")\n";
  print_remaining(summary["remaining"]);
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
  if (!summary.not_reanalyzed.empty()) {
    std::cerr << db.string() << ": " << summary.not_reanalyzed.size() << " job"
              << (summary.not_reanalyzed.size() == 1 ? "" : "s")
              << " could not be reanalyzed and keep their stored results:\n";
    for (const auto& line : summary.not_reanalyzed)
      std::cerr << "  " << rheo::util::terminal_text(line) << '\n';
    return kExitRuntime;
  }
  return kExitSuccess;
}

// --- status / query / export ------------------------------------------------------------------

std::unique_ptr<rheo::Store> open_existing(const fs::path& db) {
  if (!fs::exists(db)) throw rheo::StoreError(db.string() + ": no such database");
  return rheo::Store::open(db, rheo::Store::Mode::read_only);
}

/// The I targets and arrest boundaries of campaign C (the `targets` view) and the cost model's
/// estimate of what is left, as {"targets": [...], "remaining": {...}}; null for a campaign
/// whose stored document this build cannot read (written by another version).
json placement_and_cost(const rheo::Store& store, std::int64_t id) {
  const auto source = store.campaign_source(id);
  if (!source) return nullptr;
  std::optional<rheo::Campaign> campaign;
  try {
    campaign = rheo::campaign_states_from_json(json::parse(source->first), source->second);
  } catch (const std::exception&) {
    return nullptr;
  }
  json targets = json::array();
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  for (const auto& p : store.placements(id)) {
    targets.push_back({{"P", p.P},
                       {"N", p.N},
                       {"kind", p.kind},
                       {"target", p.target},
                       {"I_convention", p.I_convention},
                       {"tolerance", p.tolerance},
                       {"status", to_string(p.status)},
                       {"mu_ext", opt(p.mu_ext)},
                       {"I", opt(p.I)},
                       {"I_err", opt(p.I_err)},
                       {"lo", opt(p.lo)},
                       {"hi", opt(p.hi)},
                       {"probes", p.probes},
                       {"reason", p.reason}});
  }
  return {{"targets", targets},
          {"remaining", remaining_cost(*campaign, &store, id, runnable_in_store(store, id))}};
}

void print_placement_and_cost(const json& extra) {
  if (extra.is_null()) return;
  if (!extra["targets"].empty()) {
    rheo::cli::Table table({"P", "N", "target", "status", "mu_ext", "I", "probes", "reason"});
    auto num = [](const json& v) {
      return v.is_null() ? std::string("-") : fmt_g(v.get<double>());
    };
    for (const auto& p : extra["targets"]) {
      const bool boundary = p["kind"] == rheo::kArrestBoundaryKind;
      std::string mu = num(p["mu_ext"]);
      if (boundary && !p["lo"].is_null() && !p["hi"].is_null()) {
        mu += " [" + num(p["lo"]) + ", " + num(p["hi"]) + "]";
      }
      std::string I = num(p["I"]);
      if (!p["I_err"].is_null()) I += " +- " + num(p["I_err"]);
      table.add({num(p["P"]), std::to_string(p["N"].get<std::int64_t>()),
                 boundary ? std::string("arrest")
                          : (p["I_convention"] == "paper" ? "I_paper=" : "I=") + num(p["target"]),
                 p["status"].get<std::string>(), mu, I, std::to_string(p["probes"].get<int>()),
                 p["reason"].get<std::string>()});
    }
    std::cout << "targets:\n";
    table.print(std::cout);
  }
  print_remaining(extra["remaining"]);
}

int cmd_status(const fs::path& db, bool as_json) {
  const auto store = open_existing(db);
  const rheo::StatusSummary summary = store->status();
  if (as_json) {
    json doc = rheo::cli::status_to_json(summary);
    for (std::size_t k = 0; k < summary.campaigns.size() && k < doc["campaigns"].size(); ++k) {
      const json extra = placement_and_cost(*store, summary.campaigns[k].campaign_id);
      if (extra.is_null()) continue;
      doc["campaigns"][k]["targets"] = extra["targets"];
      doc["campaigns"][k]["remaining"] = extra["remaining"];
    }
    std::cout << doc.dump(2) << '\n';
  } else {
    rheo::cli::print_status(summary, db.string(), std::cout);
    // Placement and the cost model, per campaign (docs/placement.md).
    for (const auto& c : summary.campaigns) {
      const json extra = placement_and_cost(*store, c.campaign_id);
      if (extra.is_null()) continue;
      if (summary.campaigns.size() > 1) std::cout << "campaign \"" << c.name << "\":\n";
      print_placement_and_cost(extra);
    }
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

/// What a streamed output that stopped midway has printed, for its error message.
std::string output_stopped_after(std::int64_t rows) {
  if (rows == 0) return "; nothing was printed";
  return "; the output stops after row " + std::to_string(rows) + " and is incomplete";
}

int cmd_query(const fs::path& db, const std::string& sql, const std::string& format,
              const ReadBounds& bounds) {
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  if (format == "csv" || format == "json") {
    // Streamed: each row is printed as SQLite produces it, whatever the number of rows.
    rheo::RowFormatter formatter(
        format == "csv" ? rheo::ExportFormat::csv : rheo::ExportFormat::json, rheo::write_stdout);
    try {
      store->query_rows(sql, formatter);
    } catch (const rheo::StoreError& e) {
      formatter.flush();
      throw rheo::StoreError(std::string(e.what()) + output_stopped_after(formatter.rows()));
    }
    formatter.finish();
    if (format == "json") rheo::write_stdout("\n");
  } else {
    // The table's column widths need every row: collected (at most --max-rows).
    rheo::Store::QueryResult result;
    try {
      result = store->query(sql);
    } catch (const rheo::StoreError& e) {
      throw rheo::StoreError(std::string(e.what()) + output_stopped_after(0));
    }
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
               const std::string& view, const rheo::Store::ExportFilter& filter,
               const ReadBounds& bounds) {
  if (out) rheo::refuse_database_output(*out, db);  // before anything is opened or written
  auto store = open_existing(db);
  store->set_read_limits(bounds.limits());
  const auto export_format = format == "csv" ? rheo::ExportFormat::csv : rheo::ExportFormat::json;
  // Streamed into OUT's temporary file (renamed over OUT only when complete) or to stdout.
  std::optional<rheo::OutputFile> file;
  if (out) file.emplace(*out);
  const rheo::RowFormatter::Write write = [&file](std::string_view piece) {
    if (file) {
      file->write(piece);
    } else {
      rheo::write_stdout(piece);
    }
  };
  rheo::RowFormatter formatter(export_format, write);
  try {
    store->export_rows(view, formatter, filter);
  } catch (const rheo::StoreError& e) {
    if (!file) formatter.flush();
    throw rheo::StoreError(std::string(e.what()) +
                           (out ? "; nothing was written to " + out->string()
                                : output_stopped_after(formatter.rows())));
  }
  formatter.finish();
  if (format == "json") write("\n");
  if (file) file->commit();
  return kExitSuccess;
}

/// A sink that shows the control characters of a message (text from a worker or a database:
/// an escape sequence, a carriage return) as escapes before the terminal sees them; newlines
/// and tabs stay.
class TerminalSafeSink final : public spdlog::sinks::sink {
 public:
  explicit TerminalSafeSink(std::shared_ptr<spdlog::sinks::sink> inner)
      : inner_(std::move(inner)) {}
  void log(const spdlog::details::log_msg& msg) override {
    const std::string_view payload(msg.payload.data(), msg.payload.size());
    bool clean = true;
    for (char c : payload)
      clean = clean && (!rheo::util::is_control_character(c) || c == '\n' || c == '\t');
    if (clean) return inner_->log(msg);
    const std::string text = rheo::util::terminal_text(payload, /*keep_newlines=*/true);
    spdlog::details::log_msg copy = msg;
    copy.payload = spdlog::string_view_t(text.data(), text.size());
    inner_->log(copy);
  }
  void flush() override { inner_->flush(); }
  void set_pattern(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> formatter) override {
    inner_->set_formatter(std::move(formatter));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
};

void setup_logging() {
  auto sink =
      std::make_shared<TerminalSafeSink>(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  auto logger = std::make_shared<spdlog::logger>("rheosweep", sink);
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

int main(int argc, char** argv) try {
  // Past `ulimit -f` a write fails with EFBIG and its message says so ("File too large"),
  // instead of SIGXFSZ killing the process without a word (workers get the default back).
  std::signal(SIGXFSZ, SIG_IGN);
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
} catch (const std::exception& e) {  // run_command_line reports its own; this is what is left
  std::fprintf(stderr, "rheosweep: %s\n", e.what());
  return kExitRuntime;
} catch (...) {
  std::fprintf(stderr, "rheosweep: unexpected exception\n");
  return kExitRuntime;
}

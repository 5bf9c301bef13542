#pragma once
// The commands of rheosweep (docs/cli.md), one file each (<name>_command.cpp); fit, plot and
// report are analysis_commands.hpp's. Each prints its output and returns its exit code
// (exit_codes.hpp); errors are thrown (CampaignError, StoreError, UsageError, ...) for main.cpp
// to map to an exit code.
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>

#include "database_reads.hpp"
#include "rheo/runner.hpp"
#include "rheo/store.hpp"

namespace rheo::cli {

/// `validate CAMPAIGN`: the campaign's name, states and simulations, or what is wrong.
int cmd_validate(const std::filesystem::path& file);

/// `plan CAMPAIGN [--db DB] [--json]`: states, jobs and estimated cost; with DB (opened
/// read-only, never created) what `run` would do.
int cmd_plan(const std::filesystem::path& file, const std::optional<std::filesystem::path>& db,
             bool as_json);

/// The options of `run` as given on the command line.
struct RunCommandOptions {
  RunOptions run;                       ///< campaign_file, db and worker_command are filled in
  std::optional<std::string> worker;    ///< --worker
  std::optional<int> timeout_s;         ///< --timeout
  double kill_grace_s = 30;             ///< --kill-grace
  std::optional<double> retry_delay_s;  ///< --retry-delay
};

/// `run CAMPAIGN --db DB`: every job without a result, until done or stopped.
int cmd_run(const std::filesystem::path& file, const std::filesystem::path& db,
            RunCommandOptions options);

/// `status --db DB [--json]`: progress per state, failures, placement and remaining cost.
int cmd_status(const std::filesystem::path& db, bool as_json);

/// `query --db DB SQL`: one read-only statement, as a table, CSV or JSON (FORMAT).
int cmd_query(const std::filesystem::path& db, const std::string& sql, const std::string& format,
              const ReadBounds& bounds);

/// `export --db DB --format FORMAT`: a view as CSV or JSON, to OUT (replaced only when
/// complete) or stdout.
int cmd_export(const std::filesystem::path& db, const std::string& format,
               const std::optional<std::filesystem::path>& out, const std::string& view,
               const Store::ExportFilter& filter, const ReadBounds& bounds);

/// `reanalyze --db DB [--campaign NAME]`: every finished job's statistics recomputed from its
/// stored series.
int cmd_reanalyze(const std::filesystem::path& db, const std::optional<std::string>& campaign);

}  // namespace rheo::cli

#pragma once
// The Store owns every SQL statement of rheosweep. One writer (the orchestrator); WAL mode;
// foreign keys on; every state change is one transaction; schema in db/ with
// PRAGMA user_version migrations. Reference: docs/database.md.
#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "rheo/attempt_outcome.hpp"
#include "rheo/campaign.hpp"
#include "rheo/job_status.hpp"
#include "rheo/placement_role.hpp"
#include "rheo/result_event.hpp"
#include "rheo/run_analysis.hpp"

struct sqlite3;

namespace rheo::sql {
/// Closes a connection (sqlite3_close_v2; nothing for null).
struct CloseConnection {
  void operator()(sqlite3* db) const noexcept;
};
/// An open SQLite connection, closed when it goes.
using Connection = std::unique_ptr<sqlite3, CloseConnection>;
}  // namespace rheo::sql

namespace rheo {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A worker's series.csv whose content is malformed (a row that is no row of numbers, a step
/// that does not increase, a bad header): bad data, not a store failure, so nothing a retry or
/// the next run fixes (the attempt is `invalid_result`). what(): "FILE:LINE: what".
class SeriesFormatError : public StoreError {
 public:
  using StoreError::StoreError;
};

/// parse_job_status (rheo/job_status.hpp) for a name read from the database or an event;
/// throws StoreError naming the valid statuses for any other text.
JobStatus job_status_from_string(const std::string& name);

struct JobRow {  // NOLINT(bugprone-exception-escape): implicit members only move and free
  std::string job_id;
  JobStatus status = JobStatus::pending;
  std::int64_t N = 0;
  double P = 0, mu_ext = 0;
  int realization = 0;
  std::uint32_t seed = 0;
  nlohmann::json spec;  ///< JOB.json document (without job_dir); null when read without it
  int mpi_ranks = 1;    ///< the spec's mpi_ranks
  std::int64_t min_steps = 0, max_steps = 0;  ///< the spec's run bounds
  std::string job_dir;
  int attempts = 0;  ///< attempts started so far
  double cost = 0;
  std::string message;          ///< last failure reason, if any
  bool has_checkpoint = false;  ///< a checkpoint event was recorded for this job
  std::optional<std::int64_t> last_checkpoint_step;  ///< its step, when has_checkpoint
};

struct AttemptRow {
  std::int64_t attempt_id = 0;
  std::string job_id;
  std::string started_at, ended_at;  ///< ISO-8601 UTC; ended_at empty while running
  std::string host;
  std::int64_t pid = 0;
  std::string executor;     ///< "local" or "slurm"
  std::string external_id;  ///< Slurm job id, ...
  std::optional<int> exit_code;
  std::optional<AttemptOutcome> outcome;  ///< nullopt while the attempt runs
  std::string message;
};

/// How `plan`/`sync` see a campaign's job relative to the database.
struct PlanEntry {
  std::string job_id;
  enum class Kind { new_job, finished, rerun, resume } kind;
  JobStatus status = JobStatus::pending;  ///< current status when known
  bool linked = false;  ///< in the database and linked to this campaign now (in_campaign 1)
};

/// A recorded result as the reanalysis needs it.
struct StoredResult {  // NOLINT(bugprone-exception-escape): implicit members only move and free
  std::string job_id;
  JobStatus status = JobStatus::done;
  int analysis_version = 1;
  nlohmann::json event;  ///< the result event as last recorded (results.raw)
  nlohmann::json spec;   ///< the job's JOB.json document
  std::int64_t series_samples = 0;
};

/// A job of a campaign as placement sees it (Store::placement_runs).
struct PlacementJobRow {
  std::string job_id;
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  int realization = 0;
  JobStatus status = JobStatus::pending;
  std::optional<double> I, I_err, I_paper, I_paper_err;  ///< of its result
  std::string reason;
  PlacementRole role = PlacementRole::grid;  ///< placement_jobs.role
  double target = 0;
  bool in_campaign = false;  ///< linked to the campaign now
};

/// Runnable jobs (pending, or running left over) of one campaign at one point and step range.
/// min_steps and max_steps are the jobs' spec values, 0 where the spec has none.
struct RunnablePoint {
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  std::int64_t min_steps = 0, max_steps = 0;
  std::int64_t jobs = 0;
};

/// One finished run as the cost model sees it (Store::cost_samples).
struct CostSample {
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  JobStatus status = JobStatus::done;
  std::int64_t steps = 0;
  double wall_s = 0;
  int ranks = 1;
  std::optional<double> I;       ///< standard convention
  std::optional<double> strain;  ///< mean-flow strain of the run
};

/// A job placement creates (or links to one more target).
struct PlacedJob {
  PlannedJob job;
  PlacementRole role = PlacementRole::probe;  ///< probe, realization or arrest
  double target = 0;
};

/// One row of the `placements` table (the `targets` view).
struct PlacementRecord {
  double P = 0;
  std::int64_t N = 0;
  std::string kind;  ///< I_target or arrest_boundary
  double target = 0;
  std::string I_convention;  ///< paper or standard
  double tolerance = 0;
  PlacementStatus status = PlacementStatus::searching;
  std::optional<double> mu_ext, I, I_err, lo, hi;
  int probes = 0;
  std::string reason;
};

/// One row of the `points` view of a campaign (Store::rheology_points): a (P, N, mu_ext)
/// point averaged over its realizations. Both inertial-number conventions are read; the
/// analysis picks one. nullopt where the view has no number.
struct RheologyPointRow {
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  std::optional<double> I, I_err, I_paper, I_paper_err, mu, mu_err, phi, phi_err;
  std::optional<double> Z, Z_err, N1_P, N1_P_err, N0_P, N0_P_err;
  bool usable = false;  ///< every realization of the point is done
  int n_realizations = 0, n_done = 0, n_arrested = 0, n_not_simple_shear = 0, n_failed = 0;
};

/// A point of a campaign with the mean over its done shear runs of their X_var columns
/// (Store::point_variances); mean_variance[k] is that of the k-th observable asked for.
struct PointVarianceRow {
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  bool usable = false;
  std::optional<double> I, I_paper;  ///< the point's (the `points` view's)
  std::vector<std::optional<double>> mean_variance;
};

/// One row of the `jamming` view of a campaign (Store::jamming_rows): a (P, N) state's
/// isotropic jobs.
struct JammingRow {
  double P = 0;
  std::int64_t N = 0;
  int n_realizations = 0, n_jammed = 0, n_failed = 0;
  std::optional<double> Z_J, Z_J_err, phi_J, phi_J_err;
};

/// A job linked to a campaign now, as the `runs` view has it (Store::campaign_runs).
struct CampaignRunRow {
  std::string job_id;
  double P = 0;
  std::int64_t N = 0;
  double mu_ext = 0;
  int realization = 0;
  JobStatus status = JobStatus::pending;
  std::string reason;             ///< the result's reason, else the job's last message
  std::optional<bool> converged;  ///< of its result; nullopt without one
  std::optional<double> I, I_paper;
  std::optional<std::int64_t> analysis_version;  ///< of its result
  JobKind kind = JobKind::shear;
};

/// One sample of a job's stored time series (Store::job_samples); NaN where it has no number.
struct JobSample {
  double time = 0, I = 0, I_paper = 0, mu = 0, phi = 0, Z = 0;
};

/// Jobs per status (indexed by index_of(JobStatus)).
struct StatusCounts {
  std::array<std::int64_t, kJobStatusCount> by_status{};
  std::int64_t& operator[](JobStatus status) { return by_status[index_of(status)]; }
  std::int64_t operator[](JobStatus status) const { return by_status[index_of(status)]; }
  bool operator==(const StatusCounts&) const = default;
};

/// `Store::status()`: what `rheosweep status` shows, read in one snapshot. The CLI turns it
/// into text or, for `--json`, into the document of docs/database.md.
struct StatusSummary {
  struct State {  ///< one (P, N) state of a campaign
    std::int64_t state_index = 0;
    double P = 0;
    std::int64_t N = 0;
    std::int64_t jobs = 0;
    StatusCounts counts;
    bool operator==(const State&) const = default;
  };
  struct Running {  ///< an open attempt
    std::int64_t attempt_id = 0;
    std::string job_id;
    double P = 0;
    std::int64_t N = 0;
    double mu_ext = 0;
    std::int64_t realization = 0;
    std::string started_at, host;
    std::int64_t pid = 0;
    std::string executor, external_id;
    std::optional<std::int64_t> last_checkpoint_step;
    bool operator==(const Running&) const = default;
  };
  struct Failure {  ///< a job whose status is failed, with its last failure reason
    std::string job_id;
    double P = 0;
    std::int64_t N = 0;
    double mu_ext = 0;
    std::int64_t realization = 0;
    std::int64_t attempts = 0;
    std::string reason;
    bool operator==(const Failure&) const = default;
  };
  struct Campaign {
    std::int64_t campaign_id = 0;
    std::string name, file, updated_at;
    std::int64_t jobs = 0;          ///< jobs currently in the campaign
    std::int64_t dropped_jobs = 0;  ///< earlier jobs no longer in it (in_campaign = 0)
    std::int64_t left = 0;          ///< pending + running
    StatusCounts counts;
    std::vector<State> states;      ///< in state order
    std::vector<Running> running;   ///< oldest attempt first
    std::vector<Failure> failures;  ///< by P, N, mu_ext, realization
    bool operator==(const Campaign&) const = default;
  };
  int schema_version = 0;
  std::vector<Campaign> campaigns;  ///< by campaign id
  std::int64_t total_jobs = 0;      ///< every job of the database, in a campaign or not
  StatusCounts total_counts;
  bool operator==(const StatusSummary&) const = default;
};

/// Throws StoreError "PATH: is a FIFO; expected a rheosweep database file" unless PATH does not
/// exist or is a regular file (through symlinks): SQLite would block on a FIFO, and a
/// directory or a device is no database (issue 17). Store::open calls it first.
void refuse_non_regular_database(const std::filesystem::path& path);

/// Output formats of Store::export_table and format_rows.
enum class ExportFormat { csv, json };

/// A job whose time series is stored (Store::recorded_series).
struct RecordedSeries {
  std::string job_id;
  std::filesystem::path job_dir;
  std::filesystem::path series_file;
};

class Store {
 public:
  enum class Mode { read_write, read_only };

  /// Opens (creating and migrating in read_write mode) the database at PATH. In read_only mode
  /// the connection is opened with SQLITE_OPEN_READONLY and `PRAGMA query_only`.
  /// Throws StoreError with the path and SQLite's message; for a PATH that is not a regular
  /// file (refuse_non_regular_database); and, before anything is written, for a schema version
  /// this build does not know (negative, or newer than current_schema_version()).
  static std::unique_ptr<Store> open(const std::filesystem::path& path, Mode mode);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int schema_version() const;
  /// The schema version this build creates and migrates to (db/migrations).
  static int current_schema_version();
  /// `PRAGMA integrity_check`: "ok" when the database is sound, else SQLite's report.
  std::string integrity_check() const;

  // --- campaigns and jobs ---------------------------------------------------------------
  /// What `run` would do with CAMPAIGN on this database (no side effects).
  std::vector<PlanEntry> plan(const Campaign& campaign) const;
  /// Records the campaign (by name) and its current job set in one transaction: inserts new
  /// jobs as pending, links every job to the campaign, marks jobs of earlier versions of the
  /// campaign that are no longer in it as `in_campaign = 0` (kept, queryable). Returns the id.
  std::int64_t sync_campaign(const Campaign& campaign, const std::filesystem::path& jobs_root);
  /// Jobs of the campaign that still need work (pending, or running left over), most costly first.
  /// Without WITH_SPEC, JobRow::spec stays null (`run` reads it per job at launch, job()).
  std::vector<JobRow> runnable_jobs(std::int64_t campaign_id, bool with_spec = true) const;
  /// What runnable_jobs holds, counted per point: its jobs alike for the cost model, read from
  /// the trigger-kept counts in milliseconds at 10^5 jobs.
  std::vector<RunnablePoint> runnable_points(std::int64_t campaign_id) const;
  std::optional<JobRow> job(const std::string& job_id) const;
  /// The campaign document (JSON text) and file name as last synced.
  std::optional<std::pair<std::string, std::string>> campaign_source(
      std::int64_t campaign_id) const;
  /// The id of the campaign named NAME, if it was ever synced.
  std::optional<std::int64_t> campaign_id(const std::string& name) const;

  // --- placement (docs/placement.md) -----------------------------------------------------
  /// Every job linked to the campaign now, and every job placement made for it earlier (also
  /// one a later sync unlinked), with its role and the I of its result; a job placed for two
  /// targets is listed once per target.
  std::vector<PlacementJobRow> placement_runs(std::int64_t campaign_id) const;
  /// In one transaction: inserts each job (pending) unless it exists, links it to the campaign
  /// under its state index, and records its role and target.
  void add_placement_jobs(std::int64_t campaign_id, const std::vector<PlacedJob>& jobs,
                          const std::filesystem::path& jobs_root);
  /// Replaces the campaign's rows of `placements` with RECORDS (one transaction).
  void record_placements(std::int64_t campaign_id, const std::vector<PlacementRecord>& records);
  /// Every finished run of the campaign with a result, for the cost model (rheo/cost_model.hpp).
  std::vector<CostSample> cost_samples(std::int64_t campaign_id) const;
  /// The campaign's rows of `placements`, by P, N, kind, target.
  std::vector<PlacementRecord> placements(std::int64_t campaign_id) const;

  // --- analysis reads (analysis_reads.cpp): what `fit`, `plot` and `report` read ---------
  /// Names of every campaign, in creation order.
  std::vector<std::string> campaign_names() const;
  /// CAMPAIGN's rows of the `points` view, by P, N, mu_ext (none for an unknown name).
  std::vector<RheologyPointRow> rheology_points(const std::string& campaign) const;
  /// CAMPAIGN's points that have done shear runs linked to it now, by P, N, mu_ext, with the
  /// mean over those runs of X_var for each X of OBSERVABLES, each one of kStatObservables
  /// (rheo/series_format.hpp); StoreError naming it for any other name.
  std::vector<PointVarianceRow> point_variances(const std::string& campaign,
                                                const std::vector<std::string>& observables) const;
  /// CAMPAIGN's rows of the `jamming` view, by P, N.
  std::vector<JammingRow> jamming_rows(const std::string& campaign) const;
  /// The jobs linked to CAMPAIGN now (campaign_jobs.in_campaign = 1, also those a later
  /// campaign shares), by P, N, mu_ext, realization.
  std::vector<CampaignRunRow> campaign_runs(const std::string& campaign) const;
  /// JOB_ID's stored time series in step order (empty when it has none).
  std::vector<JobSample> job_samples(const std::string& job_id) const;

  // --- attempts -------------------------------------------------------------------------
  /// Starts an attempt and sets the job running (one transaction).
  std::int64_t begin_attempt(const std::string& job_id, const std::string& executor,
                             const std::string& host, std::int64_t pid,
                             const std::string& external_id);
  /// Fills in pid/host/external id learned after launch.
  void update_attempt_launch(std::int64_t attempt_id, const std::string& host, std::int64_t pid,
                             const std::string& external_id);
  void record_checkpoint(std::int64_t attempt_id, std::int64_t step);
  /// Attempts whose ended_at is empty (left over from a crashed orchestrator).
  std::vector<AttemptRow> open_attempts() const;
  /// Ends the attempt with OUTCOME; sets the job to NEW_STATUS with MESSAGE (one transaction).
  /// Throws StoreError (and changes nothing) if the attempt is unknown or already ended, if
  /// NEW_STATUS is running, or if NEW_STATUS is a result classification (done, arrested,
  /// non_simple_shear, box_guard) but the job has no result (record_result sets those).
  void end_attempt(std::int64_t attempt_id, std::optional<int> exit_code, AttemptOutcome outcome,
                   const std::string& message, JobStatus new_status);
  /// Ends an attempt left open by a crashed orchestrator (its worker is known to be gone):
  /// outcome "lost", message REASON; a job still `running` goes back to `pending` so that it is
  /// runnable again (resuming from its last checkpoint). Throws StoreError if not open.
  void abandon_attempt(std::int64_t attempt_id, const std::string& reason);
  /// Records the exit code of an attempt already ended by record_result (the process exits
  /// after its result event). Throws StoreError if the attempt is unknown.
  void set_attempt_exit_code(std::int64_t attempt_id, int exit_code);
  /// Points job JOB_ID at directory DIR (the sweep folder was moved: job directories live next
  /// to the database). Refused (StoreError) while the job has an open attempt.
  void set_job_dir(const std::string& job_id, const std::filesystem::path& dir);
  /// Provenance from the worker's `hello` event. A non-empty NOTE (the worker resumed from an
  /// older checkpoint because the newest was unusable) becomes the attempt's message while it
  /// runs, and is kept before whatever message the attempt ends with ("NOTE; MESSAGE").
  void record_worker_hello(std::int64_t attempt_id, const std::string& worker,
                           const std::string& lammps_version, const std::string& note = "");
  /// Every attempt of JOB_ID, oldest first.
  std::vector<AttemptRow> attempts(const std::string& job_id) const;

  // --- results --------------------------------------------------------------------------
  /// Records a worker's `result` event and imports its series file (one transaction): the
  /// job's status becomes the result's classification, the attempt ends with outcome
  /// "result". A job has at most one result: a second call for the same job throws StoreError
  /// and changes nothing. The attempt must be open and belong to JOB_ID. A relative SERIES_CSV
  /// is resolved against the job's directory. A malformed series file throws StoreError
  /// "FILE:LINE: ..." and changes nothing. A RESULT classified `failed`, or naming another
  /// job, is refused (StoreError). Event fields: docs/database.md "Results".
  void record_result(std::int64_t attempt_id, const std::string& job_id, const ResultEvent& result,
                     const std::filesystem::path& series_csv);

  // --- reanalysis -----------------------------------------------------------------------
  /// Every recorded result (of CAMPAIGN's jobs when given), by job id.
  std::vector<StoredResult> stored_results(const std::optional<std::string>& campaign) const;
  /// Results whose analysis_version is below ANALYSIS_VERSION.
  int stale_result_count(int analysis_version) const;
  /// Visits the stored samples of JOB_ID from row FIRST_ROW on, in step order (NULL -> NaN).
  /// The jobs linked to CAMPAIGN_ID whose series the database holds: their directory and the
  /// series file their result names (results.raw's series_file, series.csv by default).
  std::vector<RecordedSeries> recorded_series(std::int64_t campaign_id) const;
  /// Stores ROWS (every column of kSeriesColumns, step first, in increasing step) as JOB_ID's
  /// time series, replacing any, in one transaction: what record_result does with a worker's
  /// file, for importers of series written elsewhere, benchmarks and tests. The derived columns
  /// of ROWS (all but kStoredSeriesColumns) are not kept: reading back recomputes them from the
  /// measured ones, with MEAN_DIAMETER (the packing's) and the spec's rho_p.
  void store_series(const std::string& job_id, const std::vector<SeriesValues>& rows,
                    double mean_diameter);
  void scan_samples(const std::string& job_id, std::int64_t first_row,
                    const std::function<void(const SeriesValues&)>& visit) const;
  /// Replaces the analysis of JOB_ID's result with EVENT's (status, reason, converged, the
  /// analysis fields and every statistic; raw becomes EVENT.raw) and sets the job's status, in
  /// one transaction. Throws StoreError (changing nothing) if the job has no result or EVENT is
  /// classified `failed`.
  void replace_analysis(const std::string& job_id, const ResultEvent& event);

  // --- reading --------------------------------------------------------------------------
  StatusSummary status() const;
  struct QueryResult {
    std::vector<std::string> columns;
    std::vector<std::vector<nlohmann::json>> rows;  ///< null, integer, real or string cells
  };
  /// Runs SQL on a read_only store. A statement that would write throws StoreError
  /// ("query is read-only: ...") and changes nothing.
  /// Several statements separated by ';' are all checked before any runs; the result is the
  /// last statement's. Throws StoreError on a read_write store.
  QueryResult query(const std::string& sql) const;
  /// Receives the rows of a streamed read in order: columns() once, then row() per row, each
  /// as soon as SQLite produces it (nothing is collected). An exception from the sink stops
  /// the read and propagates.
  class RowSink {
   public:
    virtual ~RowSink() = default;
    virtual void columns(const std::vector<std::string>& names) = 0;
    virtual void row(const std::vector<nlohmann::json>& cells) = 0;  ///< null/int/real/string
  };
  /// query() streamed into SINK: the same checks, then the last statement's rows (the
  /// earlier statements run and their rows are dropped). The read limits hold as for query(),
  /// but rows before the one over --max-rows, or before the timeout, have reached SINK.
  void query_rows(const std::string& sql, RowSink& sink) const;
  /// Every row of the public view VIEW ("runs" or "points"), ordered by its key, as CSV
  /// (header line, RFC 4180 quoting, NULL as an empty field) or as a JSON array of objects.
  /// Throws StoreError for any other view name.
  std::string export_table(const std::string& view, ExportFormat format) const;
  /// Which rows an export keeps: those of one job, or of the jobs linked to one campaign.
  struct ExportFilter {
    std::optional<std::string> job_id;
    std::optional<std::string> campaign;
  };
  /// export_table() streamed into SINK (limits as for query_rows()). VIEW may also be "samples"
  /// (the time series, ordered by job and step). FILTER narrows any of the three; a campaign
  /// that does not exist is a StoreError.
  void export_rows(const std::string& view, RowSink& sink, const ExportFilter& filter = {}) const;

  /// Rows of one derived analysis table (a table named analysis_*, db/migrations/004_fits.sql).
  struct AnalysisRows {
    std::string table;
    std::vector<std::string> columns;
    std::vector<std::vector<nlohmann::json>> rows;  ///< null, number, boolean or string cells
  };
  /// In one transaction: deletes CAMPAIGN's rows (column `campaign`) from each table and
  /// inserts the given rows (`rheosweep fit`). Needs a read-write store; refuses tables not
  /// named analysis_*. Throws StoreError; on error nothing changes.
  void replace_analysis_rows(const std::string& campaign, const std::vector<AnalysisRows>& tables);
  /// Bounds of query() and export_table(): more than MAX_ROWS rows (0: no bound) throws
  /// StoreError "more than N rows (--max-rows)..."; a statement still running after TIMEOUT
  /// (0: none) is interrupted and throws "query stopped after S s (--timeout)...".
  struct ReadLimits {
    std::int64_t max_rows = 0;
    std::chrono::milliseconds timeout{0};
  };
  void set_read_limits(const ReadLimits& limits) { read_limits_ = limits; }

  sqlite3* handle() const { return db(); }  ///< for tests and benchmarks only

 private:
  Store(sql::Connection connection, Mode mode);
  sqlite3* db() const { return connection_.get(); }
  void migrate();
  /// Moves the rows left in samples_v7 (a database from before schema 8) to the compact form,
  /// one job per transaction, then drops samples_v7 (series_rows.cpp). Reports progress on
  /// stderr for large ones.
  void finish_series_migration();
  /// Whether the jobs linked to CAMPAIGN_ID (in_campaign = 1) are exactly CAMPAIGN's jobs, each
  /// at its state index: then sync_campaign has nothing to insert or re-link.
  bool links_match(std::int64_t campaign_id, const Campaign& campaign) const;
  sql::Connection connection_;  ///< owned: closed with the Store
  Mode mode_;
  ReadLimits read_limits_;
};

/// Formats rows as CSV (header line, RFC 4180 quoting, reals round-trip exactly, NULL empty)
/// or as a JSON array of objects keyed by column name.
std::string format_rows(const Store::QueryResult& result, ExportFormat format);

/// format_rows() as the rows come: hands the text to WRITE in pieces of about 64 KiB (and the
/// rest at finish()), so that memory stays bounded whatever the number of rows. The pieces
/// joined are exactly format_rows() of the same rows. WRITE may throw (a full disk): the
/// exception propagates out of row() or finish().
class RowFormatter final : public Store::RowSink {
 public:
  using Write = std::function<void(std::string_view)>;
  RowFormatter(ExportFormat format, Write write);
  void columns(const std::vector<std::string>& names) override;
  void row(const std::vector<nlohmann::json>& cells) override;
  /// Ends the text (closes the JSON array) and hands over what is buffered.
  void finish();
  /// Hands over what is buffered without ending the text (an output cut short by an error
  /// shows every row that came before it).
  void flush();
  std::int64_t rows() const { return rows_; }

 private:
  void flush_if_full();
  ExportFormat format_;
  Write write_;
  std::vector<std::string> columns_;
  std::string buffer_;
  std::int64_t rows_ = 0;
};

}  // namespace rheo

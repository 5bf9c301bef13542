#include "rheo/store.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <variant>

#include "job_insert.hpp"
#include "read_only_open.hpp"
#include "rheo/series_format.hpp"
#include "samples_vtab.hpp"
#include "series_rows.hpp"
#include "sqlite.hpp"

namespace rheo::embedded {
extern const char* const store_schema_v1;
extern const char* const store_migration_v2;
extern const char* const store_migration_v3;
extern const char* const store_migration_v4;
extern const char* const store_migration_v5;
extern const char* const store_migration_v6;
extern const char* const store_migration_v7;
extern const char* const store_migration_v8;
extern const char* const store_views;
}  // namespace rheo::embedded

namespace rheo {
namespace {

using sql::Statement;
using sql::Transaction;

/// Schema scripts by the version they produce: [0] creates version 1 on an empty database,
/// [k] upgrades version k to k + 1. Append only; never edit a released script.
// clang-format off
const char* const* const kMigrations[] = {
    &embedded::store_schema_v1,
    &embedded::store_migration_v2,
    &embedded::store_migration_v3,
    &embedded::store_migration_v4,
    &embedded::store_migration_v5,
    &embedded::store_migration_v6,
    &embedded::store_migration_v7,
    &embedded::store_migration_v8,
};
// clang-format on
constexpr int kCurrentVersion = static_cast<int>(std::size(kMigrations));

using store_detail::kNow;
using store_detail::with_now;

std::string fnv1a_hex(std::string_view text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = kHex[hash & 0xf];
    hash >>= 4;
  }
  return out;
}

int read_user_version(sqlite3* db) {
  Statement stmt(db, "PRAGMA user_version");
  stmt.step();
  return static_cast<int>(stmt.int64(0));
}

/// Throws unless VERSION is 0 (a new file) or one of the schema versions this build knows
/// (1 .. kCurrentVersion): a negative one (an edited or damaged header) would index the
/// migrations out of range, a newer one is another rheosweep's. Called before anything is
/// written, so the file is left as it was.
void refuse_unknown_version(int version) {
  const std::string known = "1 to " + std::to_string(kCurrentVersion);
  if (version < 0)
    throw StoreError("schema version " + std::to_string(version) +
                     " (PRAGMA user_version) is not a rheosweep schema version (" + known +
                     "): the header was edited or is damaged; the file is left as it is");
  if (version > kCurrentVersion)
    throw StoreError("schema version " + std::to_string(version) +
                     " is newer than this rheosweep (it knows " + known +
                     "): use the rheosweep that wrote it; the file is left as it is");
}

/// The message of an ending attempt: ?3, after the note its hello left (record_worker_hello).
constexpr std::string_view kKeepNote =
    "CASE WHEN message = '' THEN ?3 WHEN ?3 = '' THEN message ELSE message || '; ' || ?3 END";

constexpr std::string_view kJobColumns =
    "j.job_id, j.status, j.N, j.P, j.mu_ext, j.realization, j.seed, j.spec, j.job_dir, "
    "j.attempts, j.cost, j.message, j.last_checkpoint_step, "
    "coalesce(json_extract(j.spec, '$.mpi_ranks'), 1), "
    "coalesce(json_extract(j.spec, '$.run.min_steps'), 0), "
    "coalesce(json_extract(j.spec, '$.run.max_steps'), 0)";
/// kJobColumns with the spec left out (NULL).
constexpr std::string_view kJobColumnsWithoutSpec =
    "j.job_id, j.status, j.N, j.P, j.mu_ext, j.realization, j.seed, NULL, j.job_dir, "
    "j.attempts, j.cost, j.message, j.last_checkpoint_step, "
    "coalesce(json_extract(j.spec, '$.mpi_ranks'), 1), "
    "coalesce(json_extract(j.spec, '$.run.min_steps'), 0), "
    "coalesce(json_extract(j.spec, '$.run.max_steps'), 0)";

JobRow read_job(const Statement& stmt) {
  JobRow row;
  row.job_id = stmt.text(0);
  row.status = job_status_from_string(stmt.text(1));
  row.N = stmt.int64(2);
  row.P = stmt.real(3);
  row.mu_ext = stmt.real(4);
  row.realization = static_cast<int>(stmt.int64(5));
  row.seed = static_cast<std::uint32_t>(stmt.int64(6));
  if (!stmt.is_null(7)) row.spec = nlohmann::json::parse(stmt.text(7));
  row.job_dir = stmt.text(8);
  row.attempts = static_cast<int>(stmt.int64(9));
  row.cost = stmt.real(10);
  row.message = stmt.text(11);
  row.has_checkpoint = !stmt.is_null(12);
  if (row.has_checkpoint) row.last_checkpoint_step = stmt.int64(12);
  row.mpi_ranks = static_cast<int>(stmt.int64(13));
  row.min_steps = stmt.int64(14);
  row.max_steps = stmt.int64(15);
  return row;
}

constexpr std::string_view kAttemptColumns =
    "attempt_id, job_id, started_at, coalesce(ended_at, ''), host, pid, executor, external_id, "
    "exit_code, outcome, message";

AttemptRow read_attempt(const Statement& stmt) {
  AttemptRow row;
  row.attempt_id = stmt.int64(0);
  row.job_id = stmt.text(1);
  row.started_at = stmt.text(2);
  row.ended_at = stmt.text(3);
  row.host = stmt.text(4);
  row.pid = stmt.int64(5);
  row.executor = stmt.text(6);
  row.external_id = stmt.text(7);
  if (!stmt.is_null(8)) row.exit_code = static_cast<int>(stmt.int64(8));
  row.outcome = stmt.text(9);
  row.message = stmt.text(10);
  return row;
}

struct OpenAttempt {
  std::string job_id;
  bool open = false;
  std::string outcome;
};

OpenAttempt find_attempt(sqlite3* db, std::int64_t attempt_id) {
  Statement stmt(db, "SELECT job_id, ended_at IS NULL, outcome FROM attempts WHERE attempt_id = ?");
  stmt.bind(1, attempt_id);
  if (!stmt.step()) throw StoreError("attempt " + std::to_string(attempt_id) + ": no such attempt");
  return {stmt.text(0), stmt.int64(1) != 0, stmt.text(2)};
}

OpenAttempt find_open_attempt(sqlite3* db, std::int64_t attempt_id) {
  OpenAttempt attempt = find_attempt(db, attempt_id);
  if (!attempt.open) {
    throw StoreError("attempt " + std::to_string(attempt_id) + " of job " + attempt.job_id +
                     " already ended (outcome '" + attempt.outcome + "')");
  }
  return attempt;
}

nlohmann::json cell(sqlite3_stmt* stmt, int column) {
  switch (sqlite3_column_type(stmt, column)) {
    case SQLITE_NULL:
      return nullptr;
    case SQLITE_INTEGER:
      return sqlite3_column_int64(stmt, column);
    case SQLITE_FLOAT:
      return sqlite3_column_double(stmt, column);
    case SQLITE_BLOB: {
      const auto* bytes = static_cast<const unsigned char*>(sqlite3_column_blob(stmt, column));
      const int size = sqlite3_column_bytes(stmt, column);
      static constexpr char kHex[] = "0123456789abcdef";
      std::string out = "x'";
      for (int i = 0; i < size; ++i) {
        out += kHex[bytes[i] >> 4];
        out += kHex[bytes[i] & 0xf];
      }
      return out + "'";
    }
    default: {
      const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, column));
      return std::string(text ? text : "",
                         static_cast<std::size_t>(sqlite3_column_bytes(stmt, column)));
    }
  }
}

/// Progress handler of a bounded read: non-zero (interrupt) once the deadline has passed.
int past_deadline(void* deadline) {
  return std::chrono::steady_clock::now() >
                 *static_cast<const std::chrono::steady_clock::time_point*>(deadline)
             ? 1
             : 0;
}

/// Streams the rows of STMT into SINK, at most LIMITS.max_rows (0: any number) within
/// LIMITS.timeout (0: none).
void stream(Statement& stmt, Store::RowSink& sink, const Store::ReadLimits& limits = {}) {
  const int count = sqlite3_column_count(stmt.handle());
  std::vector<std::string> columns;
  columns.reserve(count);
  for (int c = 0; c < count; ++c) columns.emplace_back(sqlite3_column_name(stmt.handle(), c));
  sink.columns(columns);
  sqlite3* db = sqlite3_db_handle(stmt.handle());
  const auto deadline = std::chrono::steady_clock::now() + limits.timeout;
  struct HandlerGuard {
    sqlite3* db;
    ~HandlerGuard() { sqlite3_progress_handler(db, 0, nullptr, nullptr); }
  } guard{db};
  if (limits.timeout.count() > 0) {
    sqlite3_progress_handler(db, 10000, past_deadline,
                             const_cast<void*>(static_cast<const void*>(&deadline)));
  }
  std::int64_t rows = 0;
  std::vector<nlohmann::json> row;
  for (;;) {
    bool more = false;
    try {
      more = stmt.step();
    } catch (const StoreError&) {
      if (limits.timeout.count() > 0 && std::chrono::steady_clock::now() > deadline) {
        throw StoreError("query stopped after " + std::to_string(limits.timeout.count() / 1000) +
                         " s (--timeout)");
      }
      throw;
    }
    if (!more) break;
    if (limits.max_rows > 0 && rows >= limits.max_rows) {
      throw StoreError("more than " + std::to_string(limits.max_rows) +
                       " rows (--max-rows): add a LIMIT or raise --max-rows");
    }
    row.clear();
    row.reserve(static_cast<std::size_t>(count));
    for (int c = 0; c < count; ++c) row.push_back(cell(stmt.handle(), c));
    sink.row(row);
    ++rows;
  }
}

/// Keeps every row (query(), export_table()).
class CollectingSink final : public Store::RowSink {
 public:
  explicit CollectingSink(Store::QueryResult& result) : result_(result) {}
  void columns(const std::vector<std::string>& names) override { result_.columns = names; }
  void row(const std::vector<nlohmann::json>& cells) override { result_.rows.push_back(cells); }

 private:
  Store::QueryResult& result_;
};

/// Drops every row (the statements before the last of a query).
class DroppingSink final : public Store::RowSink {
 public:
  void columns(const std::vector<std::string>&) override {}
  void row(const std::vector<nlohmann::json>&) override {}
};

// --- read-only guard ---------------------------------------------------------------------

/// Pragmas that only report, even when given an argument (a table or index name).
bool is_reporting_pragma(std::string_view name) {
  static const std::set<std::string_view> kReporting{
      "table_info",     "table_xinfo",      "index_list",        "index_info",
      "index_xinfo",    "foreign_key_list", "foreign_key_check", "integrity_check",
      "quick_check",    "table_list",       "function_list",     "pragma_list",
      "collation_list", "database_list",    "compile_options",   "module_list"};
  return kReporting.count(name) != 0;
}

/// Authorizer of read_only connections: reads pass; writes, schema changes, ATTACH/DETACH and
/// pragmas that would set something are refused when the statement is prepared.
int read_only_authorizer(void*, int action, const char* arg1, const char* arg2, const char*,
                         const char*) {
  switch (action) {
    case SQLITE_SELECT:
    case SQLITE_READ:
    case SQLITE_FUNCTION:
    case SQLITE_RECURSIVE:
    case SQLITE_TRANSACTION:
    case SQLITE_SAVEPOINT:
      return SQLITE_OK;
    case SQLITE_PRAGMA:
      if (arg2 == nullptr || is_reporting_pragma(arg1 ? arg1 : "")) return SQLITE_OK;
      return SQLITE_DENY;
    case SQLITE_UPDATE:
      // sqlite3_declare_vtab's own check while the samples table connects.
      return series::samples_table_being_declared() ? SQLITE_OK : SQLITE_DENY;
    default:
      return SQLITE_DENY;
  }
}

std::string statement_head(std::string_view sql) {
  std::size_t start = sql.find_first_not_of(" \t\r\n");
  if (start == std::string_view::npos) return "";
  std::string head(sql.substr(start, 60));
  for (char& c : head) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  return sql.size() - start > 60 ? head + "..." : head;
}

}  // namespace

// --- statuses ----------------------------------------------------------------------------

JobStatus job_status_from_string(const std::string& name) {
  if (const auto status = parse_job_status(name)) return *status;
  throw StoreError("unknown job status '" + name + "' (expected " + job_status_names() + ")");
}

// --- opening and migrations --------------------------------------------------------------

Store::Store(sqlite3* db, Mode mode) : db_(db), mode_(mode) {}

Store::~Store() {
  sqlite3_close_v2(db_);
}

int Store::current_schema_version() {
  return kCurrentVersion;
}

void refuse_non_regular_database(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;  // a new database (read_write) or SQLite's own message
    throw StoreError(path.string() + ": cannot open the database: " + std::strerror(errno));
  }
  if (S_ISREG(st.st_mode)) return;
  const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                     : S_ISFIFO(st.st_mode) ? "a FIFO"
                     : S_ISCHR(st.st_mode)  ? "a character device"
                     : S_ISBLK(st.st_mode)  ? "a block device"
                     : S_ISSOCK(st.st_mode) ? "a socket"
                                            : "not a regular file";
  throw StoreError(path.string() + ": is " + kind + "; expected a rheosweep database file");
}

std::unique_ptr<Store> Store::open(const std::filesystem::path& path, Mode mode) {
  const std::string name = path.string();
  refuse_non_regular_database(path);
  sqlite3* db = nullptr;
  const int flags =
      mode == Mode::read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  // Read-only: also an archived database in a read-only directory (read_only_open.hpp).
  const int rc = mode == Mode::read_only
                     ? ((db = sql::open_read_only_connection(name)), SQLITE_OK)
                     : sqlite3_open_v2(name.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close_v2(db);
    throw StoreError(name + ": cannot open the database: " + message);
  }
  std::unique_ptr<Store> store(new Store(db, mode));
  try {
    if (series::register_samples_module(db) != SQLITE_OK) {
      throw StoreError(std::string("cannot register the samples table: ") + sqlite3_errmsg(db));
    }
    sqlite3_busy_timeout(db, 10000);
    sqlite3_extended_result_codes(db, 1);
    if (mode == Mode::read_only) {
      sql::exec(db, "PRAGMA query_only = 1");
      const int version = read_user_version(db);
      refuse_unknown_version(version);
      if (version == 0) throw StoreError("not a rheosweep database (no schema)");
      if (version != kCurrentVersion) {
        throw StoreError("schema version " + std::to_string(version) + ", this rheosweep reads " +
                         std::to_string(kCurrentVersion) +
                         (version < kCurrentVersion
                              ? " (`rheosweep reanalyze --db FILE` upgrades it and recomputes "
                                "its statistics)"
                              : ""));
      }
      {
        Statement pending(
            db, "SELECT 1 FROM sqlite_schema WHERE type = 'table' AND name = 'samples_v7'");
        if (pending.step()) {
          throw StoreError(
              "its time series are still being moved to the compact form of schema 8 (an "
              "interrupted upgrade); open it once for writing to finish, e.g. `rheosweep "
              "reanalyze --db FILE`");
        }
      }
      sqlite3_set_authorizer(db, read_only_authorizer, nullptr);
    } else {
      // Before the first write (journal mode, migrations): a version this build does not know
      // leaves the file as it was.
      refuse_unknown_version(read_user_version(db));
      sql::exec(db, "PRAGMA foreign_keys = ON");
      {
        Statement wal(db, "PRAGMA journal_mode = WAL");
        wal.step();
        const std::string journal = wal.text(0);
        if (journal != "wal" && journal != "memory") {
          throw StoreError("cannot switch to WAL mode (journal mode is " + journal + ")");
        }
      }
      sql::exec(db, "PRAGMA synchronous = NORMAL");
      // Up to 64 MiB of page cache (the default is 2 MiB): the transaction of a 10^5-job sync
      // then stays in memory instead of spilling pages to the WAL midway.
      sql::exec(db, "PRAGMA cache_size = -65536");
      const int before = read_user_version(db);
      store->migrate();
      // A migration may edit table definitions in place (003): a fresh connection parses them.
      if (before != kCurrentVersion) {
        store.reset();
        return open(path, mode);
      }
      store->finish_series_migration();
    }
  } catch (const StoreError& e) {
    throw StoreError(name + ": " + e.what());
  }
  return store;
}

void Store::migrate() {
  Transaction tx(db_);
  int version = read_user_version(db_);
  refuse_unknown_version(version);  // read again inside the transaction
  if (version == 0) {
    Statement tables(db_, "SELECT count(*) FROM sqlite_schema WHERE type = 'table'");
    tables.step();
    if (tables.int64(0) != 0) {
      throw StoreError("not a rheosweep database (it has tables but no schema version)");
    }
  }
  for (; version < kCurrentVersion; ++version) {
    try {
      sql::exec(db_, *kMigrations[version]);
    } catch (const StoreError& e) {
      throw StoreError("migrating to schema version " + std::to_string(version + 1) + ": " +
                       e.what());
    }
  }
  sql::exec(db_, embedded::store_views);
  sql::exec(db_, "PRAGMA user_version = " + std::to_string(kCurrentVersion));
  tx.commit();
}

int Store::schema_version() const {
  return read_user_version(db_);
}

std::string Store::integrity_check() const {
  Statement stmt(db_, "PRAGMA integrity_check");
  std::string report;
  while (stmt.step()) {
    if (!report.empty()) report += "\n";
    report += stmt.text(0);
  }
  return report;
}

// --- campaigns and jobs ------------------------------------------------------------------

std::vector<PlanEntry> Store::plan(const Campaign& campaign) const {
  std::vector<PlanEntry> entries;
  entries.reserve(campaign.jobs.size());
  // The jobs already linked to the campaign in one scan; any other job by its key.
  struct Linked {
    std::string status;
    std::int64_t attempts = 0;
    bool in_campaign = false;
  };
  std::unordered_map<std::string, Linked> linked;
  {
    Statement scan(db_,
                   "SELECT j.job_id, j.status, j.attempts, cj.in_campaign FROM campaigns c "
                   "JOIN campaign_jobs cj ON cj.campaign_id = c.campaign_id "
                   "JOIN jobs j ON j.job_id = cj.job_id WHERE c.name = ?");
    scan.bind(1, campaign.name);
    linked.reserve(campaign.jobs.size());
    while (scan.step()) {
      linked.emplace(scan.text(0), Linked{scan.text(1), scan.int64(2), scan.int64(3) == 1});
    }
  }
  Statement stmt(db_, "SELECT status, attempts FROM jobs WHERE job_id = ?");
  for (const PlannedJob& planned : campaign.jobs) {
    PlanEntry entry{planned.job_id, PlanEntry::Kind::new_job, JobStatus::pending};
    std::optional<Linked> found;
    if (const auto it = linked.find(planned.job_id); it != linked.end()) {
      found = it->second;
      entry.linked = it->second.in_campaign;
    } else {
      stmt.bind(1, planned.job_id);
      if (stmt.step()) found = Linked{stmt.text(0), stmt.int64(1), false};
      stmt.reset();
    }
    if (found) {
      entry.status = job_status_from_string(found->status);
      const std::int64_t attempts = found->attempts;
      if (entry.status == JobStatus::failed) {
        entry.kind = PlanEntry::Kind::rerun;
      } else if (is_terminal(entry.status)) {
        entry.kind = PlanEntry::Kind::finished;
      } else if (entry.status == JobStatus::running || attempts > 0) {
        entry.kind = PlanEntry::Kind::resume;
      }
    }
    entries.push_back(entry);
  }
  return entries;
}

std::int64_t Store::sync_campaign(const Campaign& campaign,
                                  const std::filesystem::path& jobs_root) {
  Transaction tx(db_);
  const std::string source = campaign.document.dump();
  Statement upsert(db_, with_now("INSERT INTO campaigns (name, file, source, hash, created_at, "
                                 "updated_at) VALUES (?, ?, ?, ?, $NOW, $NOW) "
                                 "ON CONFLICT (name) DO UPDATE SET file = excluded.file, "
                                 "source = excluded.source, hash = excluded.hash, "
                                 "updated_at = excluded.updated_at"));
  upsert.bind(1, campaign.name).bind(2, campaign.file.string()).bind(3, source);
  upsert.bind(4, fnv1a_hex(source));
  upsert.run();
  Statement id(db_, "SELECT campaign_id FROM campaigns WHERE name = ?");
  id.bind(1, campaign.name);
  id.step();
  const std::int64_t campaign_id = id.int64(0);

  if (!links_match(campaign_id, campaign)) {
    Statement unlink(db_, "UPDATE campaign_jobs SET in_campaign = 0 WHERE campaign_id = ?");
    unlink.bind(1, campaign_id).run();
    // In job_id order: the ids are hashes, and inserting them sorted fills the primary-key
    // indexes of jobs and campaign_jobs page after page instead of at random places.
    std::vector<const PlannedJob*> by_id;
    by_id.reserve(campaign.jobs.size());
    for (const PlannedJob& planned : campaign.jobs) {
      if (planned.job_id.empty()) {
        throw StoreError("campaign " + campaign.name + ": a job has no id");
      }
      by_id.push_back(&planned);
    }
    std::sort(by_id.begin(), by_id.end(),
              [](const PlannedJob* a, const PlannedJob* b) { return a->job_id < b->job_id; });
    store_detail::CampaignJobInserter inserter(db_, campaign_id, jobs_root);
    for (const PlannedJob* planned : by_id) inserter.add(*planned);
  }
  Statement rerun(db_,
                  "UPDATE jobs SET status = 'pending' WHERE status = 'failed' AND job_id IN "
                  "(SELECT job_id FROM campaign_jobs WHERE campaign_id = ? AND in_campaign = 1)");
  rerun.bind(1, campaign_id).run();
  tx.commit();
  return campaign_id;
}

bool Store::links_match(std::int64_t campaign_id, const Campaign& campaign) const {
  Statement count(db_,
                  "SELECT count(*) FROM campaign_jobs WHERE campaign_id = ? AND in_campaign = 1");
  count.bind(1, campaign_id);
  count.step();
  if (count.int64(0) != static_cast<std::int64_t>(campaign.jobs.size())) return false;
  std::unordered_map<std::string, std::int64_t> linked;
  linked.reserve(campaign.jobs.size());
  Statement links(db_,
                  "SELECT job_id, state_index FROM campaign_jobs WHERE campaign_id = ? AND "
                  "in_campaign = 1");
  links.bind(1, campaign_id);
  while (links.step()) linked.emplace(links.text(0), links.int64(1));
  for (const PlannedJob& planned : campaign.jobs) {
    const auto it = linked.find(planned.job_id);
    if (it == linked.end() || it->second != static_cast<std::int64_t>(planned.state_index)) {
      return false;
    }
  }
  return true;
}

std::vector<JobRow> Store::runnable_jobs(std::int64_t campaign_id, bool with_spec) const {
  Statement stmt(db_, "SELECT " + std::string(with_spec ? kJobColumns : kJobColumnsWithoutSpec) +
                          " FROM campaign_jobs cj JOIN jobs j ON j.job_id = cj.job_id "
                          "WHERE cj.campaign_id = ? AND cj.in_campaign = 1 AND "
                          "j.status IN ('pending', 'running') ORDER BY j.cost DESC, j.job_id");
  stmt.bind(1, campaign_id);
  std::vector<JobRow> rows;
  while (stmt.step()) rows.push_back(read_job(stmt));
  return rows;
}

std::vector<RunnablePoint> Store::runnable_points(std::int64_t campaign_id) const {
  Statement stmt(db_,
                 "SELECT P, N, mu_ext, min_steps, max_steps, sum(jobs) FROM job_counts "
                 "WHERE campaign_id = ? AND in_campaign = 1 AND status IN ('pending', 'running') "
                 "GROUP BY P, N, mu_ext, min_steps, max_steps ORDER BY P, N, mu_ext");
  stmt.bind(1, campaign_id);
  std::vector<RunnablePoint> points;
  while (stmt.step()) {
    points.push_back(
        {stmt.real(0), stmt.int64(1), stmt.real(2), stmt.int64(3), stmt.int64(4), stmt.int64(5)});
  }
  return points;
}

std::optional<JobRow> Store::job(const std::string& job_id) const {
  Statement stmt(db_, "SELECT " + std::string(kJobColumns) + " FROM jobs j WHERE j.job_id = ?");
  stmt.bind(1, job_id);
  if (!stmt.step()) return std::nullopt;
  return read_job(stmt);
}

std::optional<std::int64_t> Store::campaign_id(const std::string& name) const {
  Statement stmt(db_, "SELECT campaign_id FROM campaigns WHERE name = ?");
  stmt.bind(1, name);
  if (!stmt.step()) return std::nullopt;
  return stmt.int64(0);
}

// --- attempts ----------------------------------------------------------------------------

std::int64_t Store::begin_attempt(const std::string& job_id, const std::string& executor,
                                  const std::string& host, std::int64_t pid,
                                  const std::string& external_id) {
  Transaction tx(db_);
  Statement job_stmt(db_, "SELECT status FROM jobs WHERE job_id = ?");
  job_stmt.bind(1, job_id);
  if (!job_stmt.step()) throw StoreError("job " + job_id + ": no such job");
  const JobStatus status = job_status_from_string(job_stmt.text(0));
  if (is_result_status(status)) {
    throw StoreError("job " + job_id + " already finished (" + to_string(status) +
                     "); it is never run again");
  }
  Statement open_stmt(db_, "SELECT attempt_id FROM attempts WHERE job_id = ? AND ended_at IS NULL");
  open_stmt.bind(1, job_id);
  if (open_stmt.step()) {
    throw StoreError("job " + job_id + " has an open attempt " +
                     std::to_string(open_stmt.int64(0)) + "; end or abandon it first");
  }
  Statement insert(db_, with_now("INSERT INTO attempts (job_id, started_at, host, pid, executor, "
                                 "external_id) VALUES (?, $NOW, ?, ?, ?, ?)"));
  insert.bind(1, job_id).bind(2, host).bind(3, pid).bind(4, executor).bind(5, external_id);
  insert.run();
  const std::int64_t attempt_id = sqlite3_last_insert_rowid(db_);
  Statement update(db_,
                   "UPDATE jobs SET status = 'running', attempts = attempts + 1 "
                   "WHERE job_id = ?");
  update.bind(1, job_id).run();
  tx.commit();
  return attempt_id;
}

void Store::update_attempt_launch(std::int64_t attempt_id, const std::string& host,
                                  std::int64_t pid, const std::string& external_id) {
  Transaction tx(db_);
  Statement stmt(db_,
                 "UPDATE attempts SET host = ?, pid = ?, external_id = ? WHERE attempt_id = ?");
  stmt.bind(1, host).bind(2, pid).bind(3, external_id).bind(4, attempt_id).run();
  if (sql::changes(db_) == 0) {
    throw StoreError("attempt " + std::to_string(attempt_id) + ": no such attempt");
  }
  tx.commit();
}

void Store::record_checkpoint(std::int64_t attempt_id, std::int64_t step) {
  Transaction tx(db_);
  const OpenAttempt attempt = find_attempt(db_, attempt_id);
  Statement a(db_, "UPDATE attempts SET last_checkpoint_step = ? WHERE attempt_id = ?");
  a.bind(1, step).bind(2, attempt_id).run();
  Statement j(db_, "UPDATE jobs SET last_checkpoint_step = ? WHERE job_id = ?");
  j.bind(1, step).bind(2, attempt.job_id).run();
  tx.commit();
}

std::vector<AttemptRow> Store::open_attempts() const {
  Statement stmt(db_, "SELECT " + std::string(kAttemptColumns) +
                          " FROM attempts WHERE ended_at IS NULL ORDER BY attempt_id");
  std::vector<AttemptRow> rows;
  while (stmt.step()) rows.push_back(read_attempt(stmt));
  return rows;
}

std::vector<AttemptRow> Store::attempts(const std::string& job_id) const {
  Statement stmt(db_, "SELECT " + std::string(kAttemptColumns) +
                          " FROM attempts WHERE job_id = ? ORDER BY attempt_id");
  stmt.bind(1, job_id);
  std::vector<AttemptRow> rows;
  while (stmt.step()) rows.push_back(read_attempt(stmt));
  return rows;
}

void Store::end_attempt(std::int64_t attempt_id, std::optional<int> exit_code,
                        const std::string& outcome, const std::string& message,
                        JobStatus new_status) {
  Transaction tx(db_);
  const OpenAttempt attempt = find_open_attempt(db_, attempt_id);
  if (new_status == JobStatus::running) {
    throw StoreError("attempt " + std::to_string(attempt_id) +
                     ": an ended attempt cannot leave its job running");
  }
  if (is_result_status(new_status)) {
    Statement has_result(db_, "SELECT 1 FROM results WHERE job_id = ?");
    has_result.bind(1, attempt.job_id);
    if (!has_result.step()) {
      throw StoreError("job " + attempt.job_id + " has no result; status " + to_string(new_status) +
                       " is set by record_result");
    }
  }
  Statement end(db_, with_now("UPDATE attempts SET ended_at = $NOW, exit_code = ?1, outcome = ?2, "
                              "message = " +
                              std::string(kKeepNote) + " WHERE attempt_id = ?4"));
  std::optional<std::int64_t> code;
  if (exit_code) code = *exit_code;
  end.bind(1, code).bind(2, outcome).bind(3, message).bind(4, attempt_id).run();
  Statement job(db_,
                "UPDATE jobs SET status = ?, message = CASE WHEN ? = '' THEN message ELSE ? "
                "END WHERE job_id = ?");
  job.bind(1, to_string(new_status)).bind(2, message).bind(3, message).bind(4, attempt.job_id);
  job.run();
  tx.commit();
}

void Store::abandon_attempt(std::int64_t attempt_id, const std::string& reason) {
  Transaction tx(db_);
  const OpenAttempt attempt = find_open_attempt(db_, attempt_id);
  Statement end(db_, with_now("UPDATE attempts SET ended_at = $NOW, outcome = 'lost', message = ? "
                              "WHERE attempt_id = ?"));
  end.bind(1, reason).bind(2, attempt_id).run();
  Statement job(db_,
                "UPDATE jobs SET status = 'pending', message = ? "
                "WHERE job_id = ? AND status = 'running'");
  job.bind(1, reason).bind(2, attempt.job_id).run();
  tx.commit();
}

void Store::set_attempt_exit_code(std::int64_t attempt_id, int exit_code) {
  Transaction tx(db_);
  find_attempt(db_, attempt_id);
  Statement stmt(db_, "UPDATE attempts SET exit_code = ? WHERE attempt_id = ?");
  stmt.bind(1, exit_code).bind(2, attempt_id).run();
  tx.commit();
}

void Store::set_job_dir(const std::string& job_id, const std::filesystem::path& dir) {
  Transaction tx(db_);
  Statement open(db_, "SELECT count(*) FROM attempts WHERE job_id = ? AND ended_at IS NULL");
  open.bind(1, job_id);
  open.step();
  if (open.int64(0) > 0) {
    throw StoreError("job " + job_id + ": its directory cannot move while an attempt is open");
  }
  Statement stmt(db_, "UPDATE jobs SET job_dir = ? WHERE job_id = ?");
  stmt.bind(1, dir.string()).bind(2, job_id).run();
  tx.commit();
}

void Store::record_worker_hello(std::int64_t attempt_id, const std::string& worker,
                                const std::string& lammps_version, const std::string& note) {
  Transaction tx(db_);
  find_attempt(db_, attempt_id);
  Statement stmt(db_,
                 "UPDATE attempts SET worker = ?1, lammps_version = ?2, message = CASE WHEN ?3 = "
                 "'' THEN message ELSE ?3 END WHERE attempt_id = ?4");
  stmt.bind(1, worker).bind(2, lammps_version).bind(3, note).bind(4, attempt_id).run();
  tx.commit();
}

// --- results -----------------------------------------------------------------------------

namespace {

/// The analysis columns of `results` (everything a reanalysis replaces) with their values from
/// a result event: the run summary, the analysis fields and, per kStatObservables X, X, X_var,
/// X_err, X_n, X_neff.
struct AnalysisColumn {
  std::string name;
  std::variant<std::monostate, std::int64_t, double, std::string> value;
};

using ColumnValue = decltype(AnalysisColumn::value);

template <typename T>
ColumnValue column_value(const std::optional<T>& v) {
  return v ? ColumnValue(*v) : ColumnValue(std::monostate{});
}

ColumnValue column_value(const std::optional<bool>& v) {
  return v ? ColumnValue(static_cast<std::int64_t>(*v ? 1 : 0)) : ColumnValue(std::monostate{});
}

std::vector<AnalysisColumn> analysis_columns(const ResultEvent& event) {
  std::vector<AnalysisColumn> out;
  out.push_back({"strain", column_value(event.strain)});
  out.push_back({"transient_steps", column_value(event.transient_steps)});
  out.push_back({"steady_samples", column_value(event.steady_samples)});
  out.push_back({"analysis_version", event.analysis_version.value_or(1)});
  out.push_back({"stop", event.stop.empty() ? ColumnValue(std::monostate{}) : event.stop});
  out.push_back({"blocks", column_value(event.blocks)});
  out.push_back({"block_samples", column_value(event.block_samples)});
  out.push_back({"tau_int", column_value(event.tau_int)});
  out.push_back({"decorrelated", column_value(event.decorrelated)});
  out.push_back({"targets_met", column_value(event.targets_met)});
  out.push_back({"stationary", column_value(event.stationary)});
  out.push_back({"shear_rate_window", column_value(event.shear_rate_window)});
  out.push_back({"mean_diameter", column_value(event.mean_diameter)});
  for (std::string_view x : kStatObservables) {
    const std::string name(x);
    const auto found = event.stats.find(name);
    const ResultStat stat = found == event.stats.end() ? ResultStat{} : found->second;
    out.push_back({name, column_value(stat.mean)});
    out.push_back({name + "_var", column_value(stat.var)});
    out.push_back({name + "_err", column_value(stat.err)});
    out.push_back({name + "_n", column_value(stat.n)});
    out.push_back({name + "_neff", column_value(stat.n_eff)});
  }
  return out;
}

/// RESULT's classification as a job status; throws StoreError (CONTEXT) for `failed`, which
/// is no result.
JobStatus result_status(const ResultEvent& result, const std::string& context) {
  const JobStatus status = job_status_of(result.status);
  if (!is_result_status(status)) {
    throw StoreError(context + "/status: '" + to_string(status) +
                     "' is not a result (expected done, arrested, non_simple_shear, box_guard or "
                     "not_steady)");
  }
  return status;
}

void bind_value(Statement& stmt, int index, const AnalysisColumn& column) {
  std::visit(
      [&](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          stmt.bind_null(index);
        } else {
          stmt.bind(index, v);
        }
      },
      column.value);
}

}  // namespace

void Store::record_result(std::int64_t attempt_id, const std::string& job_id,
                          const ResultEvent& result, const std::filesystem::path& series_csv) {
  const std::string context = "result of job " + job_id;
  Transaction tx(db_);
  Statement existing(db_, "SELECT attempt_id FROM results WHERE job_id = ?");
  existing.bind(1, job_id);
  if (existing.step()) {
    throw StoreError("job " + job_id + " already has a result (from attempt " +
                     std::to_string(existing.int64(0)) + "); a second one is refused");
  }
  const OpenAttempt attempt = find_open_attempt(db_, attempt_id);
  if (attempt.job_id != job_id) {
    throw StoreError("attempt " + std::to_string(attempt_id) + " belongs to job " + attempt.job_id +
                     ", not " + job_id);
  }
  Statement dir(db_, "SELECT job_dir, spec FROM jobs WHERE job_id = ?");
  dir.bind(1, job_id);
  if (!dir.step()) throw StoreError("job " + job_id + ": no such job");
  const std::filesystem::path job_dir = dir.text(0);
  const nlohmann::json spec = nlohmann::json::parse(dir.text(1), nullptr, false);

  if (!result.job_id.empty() && result.job_id != job_id) {
    throw StoreError(context + "/job_id: the event is for job \"" + result.job_id + "\"");
  }
  const JobStatus status = result_status(result, context);

  const std::filesystem::path series_path =
      series_csv.is_relative() ? job_dir / series_csv : series_csv;
  const std::int64_t samples = series::import_series_file(
      db_, job_id, series_path, series::series_constants(spec, result.mean_diameter));

  const std::vector<AnalysisColumn> analysis = analysis_columns(result);
  std::string columns =
      "job_id, attempt_id, status, reason, converged, steps, time, wall_s, series_samples, raw, "
      "recorded_at, analyzed_at";
  std::string values =
      "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, " + std::string(kNow) + ", " + std::string(kNow);
  for (const auto& column : analysis) {
    columns += ", \"" + column.name + "\"";
    values += ", ?";
  }
  Statement insert(db_, "INSERT INTO results (" + columns + ") VALUES (" + values + ")");
  insert.bind(1, job_id)
      .bind(2, attempt_id)
      .bind(3, to_string(status))
      .bind(4, result.reason)
      .bind(5, result.converged ? 1 : 0)
      .bind(6, result.steps)
      .bind(7, result.time)
      .bind(8, result.wall_s)
      .bind(9, samples)
      .bind(10, result.raw.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  int index = 11;
  for (const auto& column : analysis) bind_value(insert, index++, column);
  insert.run();

  Statement end(db_, with_now("UPDATE attempts SET ended_at = $NOW, outcome = 'result', "
                              "message = " +
                              std::string(kKeepNote) + " WHERE attempt_id = ?4"));
  end.bind(3, result.reason).bind(4, attempt_id).run();
  Statement job(db_, "UPDATE jobs SET status = ?, message = ? WHERE job_id = ?");
  job.bind(1, to_string(status)).bind(2, result.reason).bind(3, job_id).run();
  tx.commit();
}

// --- reanalysis ------------------------------------------------------------------------

std::vector<StoredResult> Store::stored_results(const std::optional<std::string>& campaign) const {
  std::string sql =
      "SELECT r.job_id, r.status, r.analysis_version, r.raw, j.spec, r.series_samples "
      "FROM results r JOIN jobs j ON j.job_id = r.job_id";
  if (campaign) {
    sql +=
        " WHERE r.job_id IN (SELECT cj.job_id FROM campaign_jobs cj JOIN campaigns c "
        "USING (campaign_id) WHERE c.name = ?)";
  }
  sql += " ORDER BY r.job_id";
  Statement stmt(db_, sql);
  if (campaign) stmt.bind(1, *campaign);
  std::vector<StoredResult> out;
  while (stmt.step()) {
    StoredResult r;
    r.job_id = stmt.text(0);
    r.status = job_status_from_string(stmt.text(1));
    r.analysis_version = static_cast<int>(stmt.int64(2));
    try {
      r.event = nlohmann::json::parse(stmt.text(3));
      r.spec = nlohmann::json::parse(stmt.text(4));
    } catch (const nlohmann::json::exception& e) {
      throw StoreError("job " + r.job_id + ": stored result or spec is not JSON: " + e.what());
    }
    r.series_samples = stmt.int64(5);
    out.push_back(std::move(r));
  }
  return out;
}

int Store::stale_result_count(int analysis_version) const {
  Statement stmt(db_, "SELECT count(*) FROM results WHERE analysis_version < ?");
  stmt.bind(1, analysis_version);
  stmt.step();
  return static_cast<int>(stmt.int64(0));
}

void Store::replace_analysis(const std::string& job_id, const ResultEvent& event) {
  const std::string context = "reanalysis of job " + job_id;
  Transaction tx(db_);
  const JobStatus status = result_status(event, context);
  const std::vector<AnalysisColumn> analysis = analysis_columns(event);
  std::string set =
      "status = ?, reason = ?, converged = ?, raw = ?, analyzed_at = " + std::string(kNow);
  for (const auto& column : analysis) set += ", \"" + column.name + "\" = ?";
  Statement update(db_, "UPDATE results SET " + set + " WHERE job_id = ?");
  update.bind(1, to_string(status))
      .bind(2, event.reason)
      .bind(3, event.converged ? 1 : 0)
      .bind(4, event.raw.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  int index = 5;
  for (const auto& column : analysis) bind_value(update, index++, column);
  update.bind(index, job_id).run();
  if (sql::changes(db_) != 1) throw StoreError(context + ": the job has no result");
  Statement job(db_, "UPDATE jobs SET status = ?, message = ? WHERE job_id = ?");
  job.bind(1, to_string(status)).bind(2, event.reason).bind(3, job_id).run();
  tx.commit();
}

// --- reading -----------------------------------------------------------------------------

StatusSummary Store::status() const {
  const sql::ReadSnapshot snapshot(db_);  // counts, running and failures from one state
  StatusSummary summary;
  summary.schema_version = schema_version();

  std::map<std::int64_t, std::size_t> index_of_campaign;
  Statement list(db_,
                 "SELECT campaign_id, name, file, updated_at, "
                 "(SELECT coalesce(sum(jobs), 0) FROM job_counts k "
                 "WHERE k.campaign_id = c.campaign_id AND k.in_campaign = 0) "
                 "FROM campaigns c ORDER BY campaign_id");
  while (list.step()) {
    index_of_campaign[list.int64(0)] = summary.campaigns.size();
    StatusSummary::Campaign& campaign = summary.campaigns.emplace_back();
    campaign.campaign_id = list.int64(0);
    campaign.name = list.text(1);
    campaign.file = list.text(2);
    campaign.updated_at = list.text(3);
    campaign.dropped_jobs = list.int64(4);
  }
  auto campaign_of = [&](std::int64_t id) -> StatusSummary::Campaign& {
    return summary.campaigns[index_of_campaign.at(id)];
  };

  // The trigger-kept counts (db/migrations/007_counts.sql), not a join over every job.
  Statement counts(db_,
                   "SELECT campaign_id, state_index, P, N, status, sum(jobs) FROM job_counts "
                   "WHERE in_campaign = 1 GROUP BY campaign_id, state_index, P, N, status "
                   "ORDER BY campaign_id, state_index, P, N");
  while (counts.step()) {
    auto& campaign = campaign_of(counts.int64(0));
    const std::int64_t state_index = counts.int64(1);
    const double P = counts.real(2);
    const std::int64_t N = counts.int64(3);
    if (campaign.states.empty() || campaign.states.back().state_index != state_index ||
        campaign.states.back().P != P || campaign.states.back().N != N) {
      campaign.states.push_back({state_index, P, N, 0, {}});
    }
    const JobStatus status = job_status_from_string(counts.text(4));
    const std::int64_t n = counts.int64(5);
    auto& state = campaign.states.back();
    state.jobs += n;
    state.counts[status] += n;
    campaign.jobs += n;
    campaign.counts[status] += n;
    if (!is_terminal(status)) campaign.left += n;
  }

  Statement all(db_, "SELECT status, count(*) FROM jobs GROUP BY status");
  while (all.step()) {
    summary.total_counts[job_status_from_string(all.text(0))] = all.int64(1);
    summary.total_jobs += all.int64(1);
  }

  Statement running(db_,
                    "SELECT cj.campaign_id, a.attempt_id, a.job_id, a.started_at, a.host, "
                    "a.pid, a.executor, a.external_id, a.last_checkpoint_step, j.P, j.N, "
                    "j.mu_ext, j.realization FROM attempts a "
                    "JOIN jobs j ON j.job_id = a.job_id "
                    "JOIN campaign_jobs cj ON cj.job_id = a.job_id AND cj.in_campaign = 1 "
                    "WHERE a.ended_at IS NULL ORDER BY a.attempt_id");
  while (running.step()) {
    StatusSummary::Running entry;
    entry.attempt_id = running.int64(1);
    entry.job_id = running.text(2);
    entry.started_at = running.text(3);
    entry.host = running.text(4);
    entry.pid = running.int64(5);
    entry.executor = running.text(6);
    entry.external_id = running.text(7);
    if (!running.is_null(8)) entry.last_checkpoint_step = running.int64(8);
    entry.P = running.real(9);
    entry.N = running.int64(10);
    entry.mu_ext = running.real(11);
    entry.realization = running.int64(12);
    campaign_of(running.int64(0)).running.push_back(std::move(entry));
  }

  Statement failures(db_,
                     "SELECT cj.campaign_id, j.job_id, j.P, j.N, j.mu_ext, j.realization, "
                     "j.attempts, j.message FROM jobs j "
                     "JOIN campaign_jobs cj ON cj.job_id = j.job_id AND cj.in_campaign = 1 "
                     "WHERE j.status = 'failed' ORDER BY cj.campaign_id, j.P, j.N, "
                     "j.mu_ext, j.realization");
  while (failures.step()) {
    campaign_of(failures.int64(0))
        .failures.push_back({failures.text(1), failures.real(2), failures.int64(3),
                             failures.real(4), failures.int64(5), failures.int64(6),
                             failures.text(7)});
  }
  return summary;
}

void Store::query_rows(const std::string& sql, RowSink& sink) const {
  if (mode_ != Mode::read_only) {
    throw StoreError("query needs a database opened read-only");
  }
  std::vector<std::unique_ptr<Statement>> statements;
  const char* tail = sql.c_str();
  const char* const end = sql.c_str() + sql.size();
  int number = 0;
  while (tail < end) {
    const char* start = tail;
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v2(db_, start, static_cast<int>(end - start), &raw, &tail);
    const std::string text(start, static_cast<std::size_t>(tail - start));
    if (rc != SQLITE_OK) {
      std::string message = sqlite3_errmsg(db_);
      if ((rc & 0xff) == SQLITE_AUTH) {
        throw StoreError("query is read-only: `" + statement_head(text) + "` is refused (" +
                         message + ")");
      }
      throw StoreError("query: `" + statement_head(text) + "`: " + message);
    }
    if (raw == nullptr) continue;  // whitespace or a comment
    ++number;
    sqlite3_finalize(raw);
    auto stmt = std::make_unique<Statement>(db_, text);
    if (!sqlite3_stmt_readonly(stmt->handle())) {
      throw StoreError("query is read-only: `" + statement_head(text) +
                       "` would write (statement " + std::to_string(number) + ")");
    }
    statements.push_back(std::move(stmt));
  }
  if (statements.empty()) throw StoreError("query: no SQL statement given");
  DroppingSink dropped;
  for (std::size_t k = 0; k < statements.size(); ++k) {
    stream(*statements[k], k + 1 == statements.size() ? sink : dropped, read_limits_);
  }
}

Store::QueryResult Store::query(const std::string& sql) const {
  QueryResult result;
  CollectingSink sink(result);
  query_rows(sql, sink);
  return result;
}

std::string Store::export_table(const std::string& view, ExportFormat format) const {
  std::string text;
  RowFormatter formatter(format, [&text](std::string_view piece) { text += piece; });
  export_rows(view, formatter);
  formatter.finish();
  return text;
}

void Store::export_rows(const std::string& view, RowSink& sink, const ExportFilter& filter) const {
  if (filter.campaign) {
    Statement exists(db_, "SELECT 1 FROM campaigns WHERE name = ?");
    exists.bind(1, *filter.campaign);
    if (!exists.step()) throw StoreError("export: no campaign named '" + *filter.campaign + "'");
  }
  std::string sql;
  if (view == "runs" || view == "points") {
    sql = "SELECT * FROM " + view + " WHERE (?1 IS NULL OR campaign = ?1)";
    if (view == "runs") sql += " AND (?2 IS NULL OR job_id = ?2)";
    sql += view == "runs" ? " ORDER BY campaign, P, N, mu_ext, realization, job_id"
                          : " ORDER BY campaign, state_index, P, N, mu_ext";
    if (view == "points" && filter.job_id) {
      throw StoreError("export: --job selects runs or samples; the points view has no job");
    }
  } else if (view == "samples") {
    if (filter.job_id) {
      sql = "SELECT * FROM samples WHERE job_id = ?2 ORDER BY step";
    } else if (filter.campaign) {
      sql =
          "SELECT s.* FROM campaign_jobs cj JOIN campaigns c USING (campaign_id) "
          "CROSS JOIN samples s ON s.job_id = cj.job_id WHERE c.name = ?1 AND cj.in_campaign = 1 "
          "ORDER BY cj.job_id, s.step";
    } else {
      sql = "SELECT * FROM samples ORDER BY job_id, step";
    }
  } else {
    throw StoreError("export: unknown view '" + view + "' (expected runs, points or samples)");
  }
  Statement stmt(db_, sql);
  if (filter.campaign && sql.find("?1") != std::string::npos) stmt.bind(1, *filter.campaign);
  if (filter.job_id && sql.find("?2") != std::string::npos) stmt.bind(2, *filter.job_id);
  stream(stmt, sink, read_limits_);
}

namespace store_detail {

std::string with_now(std::string_view sql) {
  std::string out(sql);
  for (std::size_t at = out.find("$NOW"); at != std::string::npos; at = out.find("$NOW")) {
    out.replace(at, 4, kNow);
  }
  return out;
}

CampaignJobInserter::CampaignJobInserter(sqlite3* db, std::int64_t campaign_id,
                                         std::filesystem::path jobs_root)
    : insert_job_(db, with_now("INSERT INTO jobs (job_id, N, P, mu_ext, realization, seed, spec, "
                               "job_dir, status, cost, created_at, kind) VALUES "
                               "(?, ?, ?, ?, ?, ?, ?, ?, 'pending', ?, $NOW, ?) "
                               "ON CONFLICT (job_id) DO NOTHING")),
      link_(db,
            "INSERT INTO campaign_jobs (campaign_id, job_id, state_index, in_campaign) "
            "VALUES (?, ?, ?, 1) ON CONFLICT (campaign_id, job_id) DO UPDATE SET "
            "in_campaign = 1, state_index = excluded.state_index"),
      campaign_id_(campaign_id),
      jobs_root_(std::move(jobs_root)) {}

std::string CampaignJobInserter::spec_document(const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  const auto key = std::make_pair(planned.state_index, static_cast<int>(spec.kind));
  auto it = documents_.find(key);
  if (it == documents_.end()) {
    nlohmann::json document = to_json(spec);
    document.erase("job_dir");
    it = documents_.emplace(key, util::JsonSplice(document, {"job_id", "mu_ext", "seed"})).first;
  }
  return it->second.fill({planned.job_id, spec.mu_ext, spec.seed});
}

void CampaignJobInserter::add(const PlannedJob& planned) {
  const JobSpec& spec = planned.spec;
  insert_job_.bind(1, planned.job_id)
      .bind(2, spec.N)
      .bind(3, spec.P)
      .bind(4, spec.mu_ext)
      .bind(5, planned.realization)
      .bind(6, static_cast<std::int64_t>(spec.seed))
      .bind(7, spec_document(planned))
      .bind(8, (jobs_root_ / planned.job_id).string())
      .bind(9, planned.cost)
      .bind(10, to_string(spec.kind));
  insert_job_.run();
  link_.bind(1, campaign_id_)
      .bind(2, planned.job_id)
      .bind(3, static_cast<std::int64_t>(planned.state_index));
  link_.run();
}

}  // namespace store_detail
}  // namespace rheo

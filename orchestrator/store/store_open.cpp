#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "read_only_open.hpp"
#include "rheo/store.hpp"
#include "samples_vtab.hpp"
#include "sqlite.hpp"
#include "store_internal.hpp"

// Opening a database: the file checks, the connection's settings, the schema migrations.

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

}  // namespace

JobStatus job_status_from_string(const std::string& name) {
  if (const auto status = parse_job_status(name)) return *status;
  throw StoreError("unknown job status '" + name + "' (expected " + job_status_names() + ")");
}

// --- opening and migrations --------------------------------------------------------------

Store::Store(sql::Connection connection, Mode mode)
    : connection_(std::move(connection)), mode_(mode) {}

Store::~Store() = default;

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
  sql::Connection connection(db);  // closed on every path that leaves before the Store owns it
  if (rc != SQLITE_OK) {
    throw StoreError(
        name + ": cannot open the database: " + (db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)));
  }
  std::unique_ptr<Store> store(new Store(std::move(connection), mode));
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
      sqlite3_set_authorizer(db, store_detail::read_only_authorizer, nullptr);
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
  Transaction tx(db());
  int version = read_user_version(db());
  refuse_unknown_version(version);  // read again inside the transaction
  if (version == 0) {
    Statement tables(db(), "SELECT count(*) FROM sqlite_schema WHERE type = 'table'");
    tables.step();
    if (tables.int64(0) != 0) {
      throw StoreError("not a rheosweep database (it has tables but no schema version)");
    }
  }
  for (; version < kCurrentVersion; ++version) {
    try {
      sql::exec(db(), *kMigrations[version]);
    } catch (const StoreError& e) {
      throw StoreError("migrating to schema version " + std::to_string(version + 1) + ": " +
                       e.what());
    }
  }
  sql::exec(db(), embedded::store_views);
  sql::exec(db(), "PRAGMA user_version = " + std::to_string(kCurrentVersion));
  tx.commit();
}

int Store::schema_version() const {
  return read_user_version(db());
}

std::string Store::integrity_check() const {
  Statement stmt(db(), "PRAGMA integrity_check");
  std::string report;
  while (stmt.step()) {
    if (!report.empty()) report += "\n";
    report += stmt.text(0);
  }
  return report;
}

}  // namespace rheo

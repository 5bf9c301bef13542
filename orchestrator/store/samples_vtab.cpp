#include "samples_vtab.hpp"

#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>

#include "series_reader.hpp"

namespace rheo::series {
namespace {

constexpr int kJobColumn = 0;
constexpr int kStepColumn = 1;  // then column 1 + i is kSeriesColumns[i]

enum IndexBits : int {
  kByJob = 1,
  kStepEq = 2,
  kStepLower = 4,
  kStepUpper = 8,
};

struct SamplesTable {
  sqlite3_vtab base{};  // first: SQLite casts between the two
  sqlite3* db = nullptr;
  std::string schema;
};

struct SamplesCursor {
  sqlite3_vtab_cursor base{};
  SamplesTable* table = nullptr;
  std::unique_ptr<JobSeriesReader> reader;
  sqlite3_stmt* jobs = nullptr;  ///< every job with a series, in job_id order (a full scan)
  std::string job_id;
  JobSeriesReader::ColumnSet columns = JobSeriesReader::kEveryColumn;
  std::int64_t min_step = std::numeric_limits<std::int64_t>::min();
  std::int64_t max_step = std::numeric_limits<std::int64_t>::max();
  SeriesValues row{};
  sqlite3_int64 rowid = 0;
  bool eof = true;
};

std::string create_statement() {
  std::string sql = "CREATE TABLE x(job_id TEXT";
  for (std::size_t i = 0; i < kSeriesColumns.size(); ++i) {
    sql += ", \"" + std::string(kSeriesColumns[i]) + "\"";
    sql += i == 0 ? " INTEGER" : " REAL";
  }
  return sql + ")";
}

int fail(sqlite3_vtab* vtab, const char* what) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf("samples: %s", what);
  return SQLITE_ERROR;
}

thread_local bool declaring = false;

int connect(sqlite3* db, void*, int, const char* const* argv, sqlite3_vtab** out, char** error) {
  declaring = true;
  const int rc = sqlite3_declare_vtab(db, create_statement().c_str());
  declaring = false;
  if (rc != SQLITE_OK) {
    *error = sqlite3_mprintf("samples: %s", sqlite3_errmsg(db));
    return rc;
  }
  sqlite3_vtab_config(db, SQLITE_VTAB_INNOCUOUS);
  auto* table = new (std::nothrow) SamplesTable;
  if (table == nullptr) return SQLITE_NOMEM;
  table->db = db;
  table->schema = argv[1];
  *out = &table->base;
  return SQLITE_OK;
}

int disconnect(sqlite3_vtab* vtab) {
  delete reinterpret_cast<SamplesTable*>(vtab);
  return SQLITE_OK;
}

int best_index(sqlite3_vtab*, sqlite3_index_info* info) {
  int job = -1, eq = -1, lower = -1, upper = -1;
  for (int i = 0; i < info->nConstraint; ++i) {
    const auto& c = info->aConstraint[i];
    if (c.usable == 0) continue;
    if (c.iColumn == kJobColumn && c.op == SQLITE_INDEX_CONSTRAINT_EQ) job = i;
    if (c.iColumn != kStepColumn) continue;
    if (c.op == SQLITE_INDEX_CONSTRAINT_EQ) eq = i;
    if (c.op == SQLITE_INDEX_CONSTRAINT_GT || c.op == SQLITE_INDEX_CONSTRAINT_GE) lower = i;
    if (c.op == SQLITE_INDEX_CONSTRAINT_LT || c.op == SQLITE_INDEX_CONSTRAINT_LE) upper = i;
  }
  int bits = 0, argument = 0;
  double cost = 1e9;
  // SQLite checks every constraint again (omit stays 0): the bounds only prune blocks.
  auto use = [&](int constraint, int bit) {
    if (constraint < 0) return;
    info->aConstraintUsage[constraint].argvIndex = ++argument;
    bits |= bit;
  };
  use(job, kByJob);
  use(eq, kStepEq);
  if (eq < 0) {
    use(lower, kStepLower);
    use(upper, kStepUpper);
  }
  if (job >= 0) cost = 1e4;
  if (eq >= 0) cost /= 10;
  if (lower >= 0 || upper >= 0) cost /= 2;
  // The columns the statement uses (colUsed bit 1 + i: kSeriesColumns[i]), for the cursor.
  const auto used =
      static_cast<JobSeriesReader::ColumnSet>(info->colUsed >> 1) & JobSeriesReader::kEveryColumn;
  info->idxStr = sqlite3_mprintf("%llx", static_cast<unsigned long long>(used));
  info->needToFreeIdxStr = 1;
  // Rows come in (job_id, step) order: ORDER BY job_id [, step], or step alone for one job.
  bool ordered = info->nOrderBy > 0;
  for (int i = 0; i < info->nOrderBy && ordered; ++i) {
    const int col = info->aOrderBy[i].iColumn;
    const int wanted =
        (job >= 0 && info->aOrderBy[0].iColumn == kStepColumn) ? kStepColumn + i : kJobColumn + i;
    ordered = info->aOrderBy[i].desc == 0 && col == wanted && col <= kStepColumn;
  }
  info->orderByConsumed = ordered ? 1 : 0;
  info->idxNum = bits;
  info->estimatedCost = cost;
  info->estimatedRows = job >= 0 ? 10000 : 10000000;
  return SQLITE_OK;
}

int open_cursor(sqlite3_vtab* vtab, sqlite3_vtab_cursor** out) {
  auto* table = reinterpret_cast<SamplesTable*>(vtab);
  auto* cursor = new (std::nothrow) SamplesCursor;
  if (cursor == nullptr) return SQLITE_NOMEM;
  cursor->table = table;
  try {
    cursor->reader = std::make_unique<JobSeriesReader>(table->db, table->schema);
  } catch (const std::exception& e) {
    delete cursor;
    return fail(vtab, e.what());
  }
  *out = &cursor->base;
  return SQLITE_OK;
}

int close_cursor(sqlite3_vtab_cursor* base) {
  auto* cursor = reinterpret_cast<SamplesCursor*>(base);
  sqlite3_finalize(cursor->jobs);
  delete cursor;
  return SQLITE_OK;
}

/// Moves to the next row: within the job, then (a full scan) to the next job with samples.
void advance(SamplesCursor& c) {
  while (true) {
    if (!c.job_id.empty() && c.reader->next(c.row)) {
      ++c.rowid;
      return;
    }
    if (c.jobs == nullptr) {
      c.eof = true;
      return;
    }
    const int rc = sqlite3_step(c.jobs);
    if (rc == SQLITE_DONE) {
      c.eof = true;
      return;
    }
    if (rc != SQLITE_ROW) throw std::runtime_error(sqlite3_errmsg(c.table->db));
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(c.jobs, 0));
    c.job_id = text == nullptr ? "" : text;
    if (!c.reader->start(c.job_id, c.columns, c.min_step, c.max_step)) c.job_id.clear();
  }
}

std::optional<std::int64_t> bound(sqlite3_value* v, bool lower) {
  const int type = sqlite3_value_numeric_type(v);
  if (type != SQLITE_INTEGER && type != SQLITE_FLOAT) return std::nullopt;
  if (type == SQLITE_INTEGER) return sqlite3_value_int64(v);
  const double d = sqlite3_value_double(v);
  if (std::isnan(d)) return std::nullopt;
  const double r = lower ? std::floor(d) : std::ceil(d);
  if (r <= -9.2e18) return std::numeric_limits<std::int64_t>::min();
  if (r >= 9.2e18) return std::numeric_limits<std::int64_t>::max();
  return static_cast<std::int64_t>(r);
}

int filter(sqlite3_vtab_cursor* base, int bits, const char* used, int argc, sqlite3_value** argv) {
  auto* cursor = reinterpret_cast<SamplesCursor*>(base);
  SamplesCursor& c = *cursor;
  try {
    sqlite3_finalize(c.jobs);
    c.jobs = nullptr;
    c.job_id.clear();
    c.eof = false;
    c.rowid = 0;
    c.columns = used == nullptr
                    ? JobSeriesReader::kEveryColumn
                    : static_cast<JobSeriesReader::ColumnSet>(std::strtoull(used, nullptr, 16));
    c.min_step = std::numeric_limits<std::int64_t>::min();
    c.max_step = std::numeric_limits<std::int64_t>::max();
    int next_argument = 0;
    auto argument = [&]() -> sqlite3_value* {
      return next_argument < argc ? argv[next_argument++] : nullptr;
    };
    sqlite3_value* job = (bits & kByJob) != 0 ? argument() : nullptr;
    if ((bits & kStepEq) != 0) {
      sqlite3_value* v = argument();
      if (auto lo = bound(v, true)) c.min_step = *lo;
      if (auto hi = bound(v, false)) c.max_step = *hi;
    }
    if ((bits & kStepLower) != 0) {
      if (auto lo = bound(argument(), true)) c.min_step = *lo;
    }
    if ((bits & kStepUpper) != 0) {
      if (auto hi = bound(argument(), false)) c.max_step = *hi;
    }
    if (job != nullptr) {
      if (sqlite3_value_type(job) == SQLITE_NULL) {
        c.eof = true;
        return SQLITE_OK;
      }
      const auto* text = reinterpret_cast<const char*>(sqlite3_value_text(job));
      const std::string id = text == nullptr ? "" : text;
      if (!c.reader->start(id, c.columns, c.min_step, c.max_step)) {
        c.eof = true;
        return SQLITE_OK;
      }
      c.job_id = id;
    } else {
      const std::string sql =
          "SELECT job_id FROM " + sql_identifier(c.table->schema) + ".series_jobs ORDER BY job_id";
      if (sqlite3_prepare_v2(c.table->db, sql.c_str(), -1, &c.jobs, nullptr) != SQLITE_OK) {
        return fail(base->pVtab, sqlite3_errmsg(c.table->db));
      }
    }
    advance(c);
    return SQLITE_OK;
  } catch (const std::exception& e) {
    c.eof = true;
    return fail(base->pVtab, e.what());
  }
}

int next(sqlite3_vtab_cursor* base) {
  auto* cursor = reinterpret_cast<SamplesCursor*>(base);
  try {
    advance(*cursor);
    return SQLITE_OK;
  } catch (const std::exception& e) {
    cursor->eof = true;
    return fail(base->pVtab, e.what());
  }
}

int eof(sqlite3_vtab_cursor* base) {
  return reinterpret_cast<SamplesCursor*>(base)->eof ? 1 : 0;
}

int column(sqlite3_vtab_cursor* base, sqlite3_context* context, int index) {
  const auto* cursor = reinterpret_cast<SamplesCursor*>(base);
  if (index == kJobColumn) {
    sqlite3_result_text(context, cursor->job_id.c_str(), static_cast<int>(cursor->job_id.size()),
                        SQLITE_TRANSIENT);
    return SQLITE_OK;
  }
  const double v = cursor->row[static_cast<std::size_t>(index - 1)];
  if (index == kStepColumn) {
    sqlite3_result_int64(context, static_cast<sqlite3_int64>(v));
  } else if (std::isnan(v)) {
    sqlite3_result_null(context);
  } else {
    sqlite3_result_double(context, v);
  }
  return SQLITE_OK;
}

int rowid(sqlite3_vtab_cursor* base, sqlite3_int64* out) {
  *out = reinterpret_cast<SamplesCursor*>(base)->rowid;
  return SQLITE_OK;
}

/// The table is read-only: a write is refused here, after the authorizer of a read-only
/// connection has refused it by its own rule (SQLITE_AUTH).
int update(sqlite3_vtab* vtab, int, sqlite3_value**, sqlite3_int64*) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf(
      "samples is read-only: a job's series is written with its result (Store::record_result)");
  return SQLITE_READONLY;
}

sqlite3_module make_module() {
  sqlite3_module m{};
  m.iVersion = 0;
  m.xCreate = connect;
  m.xConnect = connect;
  m.xBestIndex = best_index;
  m.xDisconnect = disconnect;
  m.xDestroy = disconnect;
  m.xOpen = open_cursor;
  m.xClose = close_cursor;
  m.xFilter = filter;
  m.xNext = next;
  m.xEof = eof;
  m.xColumn = column;
  m.xRowid = rowid;
  m.xUpdate = update;
  return m;
}

const sqlite3_module kModule = make_module();

}  // namespace

bool samples_table_being_declared() {
  return declaring;
}

int register_samples_module(sqlite3* db) {
  return sqlite3_create_module_v2(db, kSamplesModule, &kModule, nullptr, nullptr);
}

}  // namespace rheo::series

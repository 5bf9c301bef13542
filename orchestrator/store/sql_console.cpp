#include <chrono>
#include <memory>
#include <set>
#include <string_view>

#include "rheo/store.hpp"
#include "samples_vtab.hpp"
#include "sqlite.hpp"
#include "store_internal.hpp"

// The SQL console of `query` and `export`: statements checked to be read-only, rows streamed
// with limits.

namespace rheo {
namespace {

using sql::Statement;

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

/// Pragmas that only report, even when given an argument (a table or index name).
bool is_reporting_pragma(std::string_view name) {
  static const std::set<std::string_view> kReporting{
      "table_info",     "table_xinfo",      "index_list",        "index_info",
      "index_xinfo",    "foreign_key_list", "foreign_key_check", "integrity_check",
      "quick_check",    "table_list",       "function_list",     "pragma_list",
      "collation_list", "database_list",    "compile_options",   "module_list"};
  return kReporting.count(name) != 0;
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

namespace store_detail {

/// Authorizer of read_only connections: reads pass; writes, schema changes, ATTACH/DETACH and
/// pragmas that would set something are refused when the statement is prepared.
int read_only_authorizer(void* /*unused*/, int action, const char* arg1, const char* arg2,
                         const char* /*database*/, const char* /*trigger*/) {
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

}  // namespace store_detail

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
    const int rc = sqlite3_prepare_v2(db(), start, static_cast<int>(end - start), &raw, &tail);
    const std::string text(start, static_cast<std::size_t>(tail - start));
    if (rc != SQLITE_OK) {
      std::string message = sqlite3_errmsg(db());
      if ((rc & 0xff) == SQLITE_AUTH) {
        throw StoreError("query is read-only: `" + statement_head(text) + "` is refused (" +
                         message + ")");
      }
      throw StoreError("query: `" + statement_head(text) + "`: " + message);
    }
    if (raw == nullptr) continue;  // whitespace or a comment
    ++number;
    sqlite3_finalize(raw);
    auto stmt = std::make_unique<Statement>(db(), text);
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
    Statement exists(db(), "SELECT 1 FROM campaigns WHERE name = ?");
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
  Statement stmt(db(), sql);
  if (filter.campaign && sql.find("?1") != std::string::npos) stmt.bind(1, *filter.campaign);
  if (filter.job_id && sql.find("?2") != std::string::npos) stmt.bind(2, *filter.job_id);
  stream(stmt, sink, read_limits_);
}

}  // namespace rheo

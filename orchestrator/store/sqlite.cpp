#include "sqlite.hpp"

#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace rheo::sql {
namespace {

/// The idle statements kept prepared (kKeepPrepared), per connection and SQL text.
struct KeptStatements {
  struct PerConnection {
    std::unordered_map<std::string, std::vector<sqlite3_stmt*>> idle;
    std::size_t count = 0;
  };
  std::mutex mutex;
  std::unordered_map<sqlite3*, PerConnection> connections;
};

/// Never destroyed: a connection may close during static destruction.
KeptStatements& kept_statements() {
  static auto* kept = new KeptStatements;
  return *kept;
}

}  // namespace

void CloseConnection::operator()(sqlite3* db) const noexcept {
  if (db == nullptr) return;
  KeptStatements& kept = kept_statements();
  {
    std::lock_guard lock(kept.mutex);
    if (auto it = kept.connections.find(db); it != kept.connections.end()) {
      for (auto& [sql, statements] : it->second.idle) {
        for (sqlite3_stmt* stmt : statements) sqlite3_finalize(stmt);
      }
      kept.connections.erase(it);
    }
  }
  sqlite3_close_v2(db);
}

void fail(sqlite3* db, const std::string& context) {
  throw StoreError(context + ": " + sqlite3_errmsg(db));
}

void exec(sqlite3* db, const std::string& sql) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    std::string text = message ? message : sqlite3_errmsg(db);
    sqlite3_free(message);
    std::string head = sql.substr(0, 80);
    throw StoreError("SQL `" + head + (sql.size() > 80 ? "...`" : "`") + ": " + text);
  }
}

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, nullptr) !=
      SQLITE_OK) {
    fail(db, "preparing `" + std::string(sql.substr(0, 120)) + "`");
  }
}

Statement::Statement(sqlite3* db, KeepPrepared, std::string_view sql)
    : db_(db), kept_sql_(std::string(sql)) {
  KeptStatements& kept = kept_statements();
  {
    std::lock_guard lock(kept.mutex);
    auto& connection = kept.connections[db];
    if (auto it = connection.idle.find(*kept_sql_);
        it != connection.idle.end() && !it->second.empty()) {
      stmt_ = it->second.back();
      it->second.pop_back();
      --connection.count;
    }
  }
  if (stmt_ == nullptr &&
      sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), SQLITE_PREPARE_PERSISTENT,
                         &stmt_, nullptr) != SQLITE_OK) {
    fail(db, "preparing `" + std::string(sql.substr(0, 120)) + "`");
  }
}

Statement::~Statement() {
  if (kept_sql_) {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    KeptStatements& kept = kept_statements();
    std::lock_guard lock(kept.mutex);
    // Not found: the connection closed while this statement lived (its deleter could not
    // finalize it); finalizing it now completes that close.
    if (auto it = kept.connections.find(db_);
        it != kept.connections.end() && it->second.count < kMaxKeptStatements) {
      it->second.idle[*kept_sql_].push_back(stmt_);
      ++it->second.count;
      return;
    }
  }
  sqlite3_finalize(stmt_);
}

Statement& Statement::bind(int index, std::int64_t value) {
  if (sqlite3_bind_int64(stmt_, index, value) != SQLITE_OK) fail(db_, "binding");
  return *this;
}

Statement& Statement::bind(int index, double value) {
  if (sqlite3_bind_double(stmt_, index, value) != SQLITE_OK) fail(db_, "binding");
  return *this;
}

Statement& Statement::bind(int index, const std::string& value) {
  return bind(index, std::string_view(value));
}

Statement& Statement::bind(int index, std::string_view value) {
  if (sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT,
                          SQLITE_UTF8) != SQLITE_OK) {
    fail(db_, "binding");
  }
  return *this;
}

Statement& Statement::bind_blob(int index, std::string_view bytes) {
  if (sqlite3_bind_blob64(stmt_, index, bytes.data(), bytes.size(), SQLITE_TRANSIENT) !=
      SQLITE_OK) {
    fail(db_, "binding");
  }
  return *this;
}

Statement& Statement::bind_null(int index) {
  if (sqlite3_bind_null(stmt_, index) != SQLITE_OK) fail(db_, "binding");
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(stmt_) ? sqlite3_sql(stmt_) : "";
  std::string message = sqlite3_errmsg(db_);
  sqlite3_reset(stmt_);
  throw StoreError("running `" + sql.substr(0, 120) + "`: " + message);
}

void Statement::run() {
  while (step()) {
  }
  reset();
}

void Statement::reset() {
  sqlite3_reset(stmt_);
}

int Statement::column_index(std::string_view name) const {
  const int count = sqlite3_column_count(stmt_);
  for (int c = 0; c < count; ++c) {
    const char* column = sqlite3_column_name(stmt_, c);
    if (column != nullptr && name == column) return c;
  }
  const char* sql = sqlite3_sql(stmt_);
  throw StoreError("no result column '" + std::string(name) + "' in `" + (sql ? sql : "") + "`");
}

bool Statement::is_null(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

std::int64_t Statement::int64(int column) const {
  return sqlite3_column_int64(stmt_, column);
}

double Statement::real(int column) const {
  return sqlite3_column_double(stmt_, column);
}

std::string_view Statement::blob(int column) const {
  const void* bytes = sqlite3_column_blob(stmt_, column);
  if (bytes == nullptr) return {};
  return std::string_view(static_cast<const char*>(bytes),
                          static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
}

std::string Statement::text(int column) const {
  const auto* bytes = sqlite3_column_text(stmt_, column);
  if (!bytes) return {};
  return std::string(reinterpret_cast<const char*>(bytes),
                     static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
}

std::optional<std::int64_t> Statement::optional_int64(int column) const {
  if (is_null(column)) return std::nullopt;
  return int64(column);
}

Transaction::Transaction(sqlite3* db) : db_(db) {
  exec(db, "BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  exec(db_, "COMMIT");
  done_ = true;
}

ReadSnapshot::ReadSnapshot(sqlite3* db) : db_(db) {
  exec(db, "BEGIN DEFERRED");
}

ReadSnapshot::~ReadSnapshot() {
  sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
}

}  // namespace rheo::sql

#pragma once
// Thin RAII layer over the SQLite3 C API, private to the Store. Every failure throws
// StoreError carrying SQLite's message and the statement's SQL.
#include <sqlite3.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "rheo/store.hpp"

namespace rheo::sql {

[[noreturn]] void fail(sqlite3* db, const std::string& context);

/// Runs one or more statements without results (schema scripts, pragmas).
void exec(sqlite3* db, const std::string& sql);

/// Tag of Statement's constructor for statements kept prepared between uses.
struct KeepPrepared {};
inline constexpr KeepPrepared kKeepPrepared{};

/// At most this many statements are kept prepared per connection (kKeepPrepared).
inline constexpr std::size_t kMaxKeptStatements = 64;

/// A prepared statement. Bind indices are 1-based; columns 0-based.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql);
  /// The same, kept prepared for the next Statement of the same SQL text on DB: it takes an idle
  /// one prepared earlier (SQLITE_PREPARE_PERSISTENT), and gives it back reset, its bindings
  /// cleared, when it goes (up to kMaxKeptStatements per connection; beyond, it is finalized).
  /// Preparing costs more than running most of the Store's statements (a statement that fires
  /// triggers: about 80 us). Only on a connection owned by a Connection, whose deleter
  /// finalizes them before closing it; never on a connection another program closes (the
  /// `samples` module's).
  Statement(sqlite3* db, KeepPrepared, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, int value) { return bind(index, static_cast<std::int64_t>(value)); }
  Statement& bind(int index, double value);
  Statement& bind(int index, const std::string& value);
  Statement& bind(int index, std::string_view value);
  Statement& bind(int index, const char* value) { return bind(index, std::string_view(value)); }
  Statement& bind_null(int index);
  Statement& bind_blob(int index, std::string_view bytes);
  template <class T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bind_null(index);
  }

  /// Steps once: true when a row is available, false when done. Throws on error.
  bool step();
  /// Steps to completion (for statements without rows); resets for reuse.
  void run();
  void reset();

  bool is_null(int column) const;
  std::int64_t int64(int column) const;
  double real(int column) const;
  std::string text(int column) const;
  /// The column's bytes as a blob, valid until the next step, reset or destruction.
  std::string_view blob(int column) const;
  std::optional<std::int64_t> optional_int64(int column) const;
  /// The 0-based index of the result column named NAME (its AS name); StoreError naming the
  /// column and the statement when it has none. Resolve once per statement, read per row.
  int column_index(std::string_view name) const;
  sqlite3_stmt* handle() const { return stmt_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::optional<std::string> kept_sql_;  ///< set when kept prepared: its key
};

/// BEGIN IMMEDIATE on construction; ROLLBACK in the destructor unless commit() was called.
class Transaction {
 public:
  explicit Transaction(sqlite3* db);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  sqlite3* db_;
  bool done_ = false;
};

/// BEGIN (deferred) for a consistent snapshot across several reads; ends in the destructor.
class ReadSnapshot {
 public:
  explicit ReadSnapshot(sqlite3* db);
  ~ReadSnapshot();
  ReadSnapshot(const ReadSnapshot&) = delete;
  ReadSnapshot& operator=(const ReadSnapshot&) = delete;

 private:
  sqlite3* db_;
};

/// Rows changed by the last statement on DB.
inline std::int64_t changes(sqlite3* db) {
  return sqlite3_changes64(db);
}

}  // namespace rheo::sql

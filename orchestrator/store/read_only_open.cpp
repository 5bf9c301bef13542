#include "read_only_open.hpp"

#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <filesystem>

#include "rheo/store.hpp"

namespace rheo::sql {
namespace {

/// Opens NAME with FLAGS and reads from it (the schema), so that a file SQLite cannot use fails
/// here and not at the first query. Returns the connection, or nullptr with *ERROR set.
sqlite3* try_open(const std::string& name, int flags, std::string* error) {
  sqlite3* db = nullptr;
  int rc = sqlite3_open_v2(name.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc == SQLITE_OK) {
    sqlite3_extended_result_codes(db, 1);
    sqlite3_busy_timeout(db, 10000);
    rc = sqlite3_exec(db, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) return db;
  }
  *error = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  sqlite3_close_v2(db);
  return nullptr;
}

/// file: URI of PATH (absolute, RFC 3986 percent-encoding of what a URI path may not hold).
std::string file_uri(const std::string& path) {
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(path, ec).string();
  std::string uri = "file:";
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (unsigned char c : ec ? path : absolute) {
    if (c == '%' || c == '?' || c == '#' || c <= 0x20 || c >= 0x7f) {
      uri += '%';
      uri += kHex[c >> 4];
      uri += kHex[c & 0xf];
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri;
}

}  // namespace

sqlite3* open_read_only_connection(const std::string& path, bool* immutable) {
  if (immutable) *immutable = false;
  std::string error;
  if (sqlite3* db = try_open(path, SQLITE_OPEN_READONLY, &error)) return db;
  // Only a file that exists and is readable gets the second way; anything else keeps the
  // first error (no such file, not a database, ...).
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
    throw StoreError(path + ": cannot open the database: " + error);
  }
  std::string immutable_error;
  sqlite3* db = try_open(file_uri(path) + "?mode=ro&immutable=1",
                         SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, &immutable_error);
  if (!db) throw StoreError(path + ": cannot open the database: " + error);
  if (immutable) *immutable = true;
  struct stat wal {};
  if (::stat((path + "-wal").c_str(), &wal) == 0 && wal.st_size > 0) {
    spdlog::warn(
        "{}: opened as immutable ({}); {}-wal holds {} bytes of transactions that are not "
        "shown: copy the database and its -wal to a writable directory to see them",
        path, error, path, static_cast<long long>(wal.st_size));
  }
  return db;
}

}  // namespace rheo::sql

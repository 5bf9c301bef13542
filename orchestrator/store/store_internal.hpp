#pragma once
// Inside the Store: what more than one of its files (store_*.cpp) needs. Not a public API.
#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace rheo::store_detail {

/// The message of an ending attempt: ?3, after the note its hello left (record_worker_hello).
inline constexpr std::string_view kKeepNote =
    "CASE WHEN message = '' THEN ?3 WHEN ?3 = '' THEN message ELSE message || '; ' || ?3 END";

/// An attempt as its ending needs it: its job, whether it is still open, its outcome so far.
struct OpenAttempt {
  std::string job_id;
  bool open = false;
  std::string outcome;
};

/// ATTEMPT_ID's row; StoreError when there is none.
OpenAttempt find_attempt(sqlite3* db, std::int64_t attempt_id);
/// find_attempt, and StoreError when the attempt has already ended.
OpenAttempt find_open_attempt(sqlite3* db, std::int64_t attempt_id);

/// Authorizer of read_only connections (sqlite3_set_authorizer): reads pass; writes, schema
/// changes, ATTACH/DETACH and pragmas that would set something are refused when the statement
/// is prepared.
int read_only_authorizer(void* unused, int action, const char* arg1, const char* arg2,
                         const char* database, const char* trigger);

}  // namespace rheo::store_detail

#pragma once
// Opening a database for reading when its directory or files are read-only (an archived
// sweep: file 0444 in a 0555 directory, a read-only mount). Private to the Store.
#include <sqlite3.h>

#include <string>

namespace rheo::sql {

/// A read-only connection to PATH that has read the schema, or throws StoreError "PATH: cannot
/// open the database: ...". First SQLITE_OPEN_READONLY as usual; if SQLite cannot use the
/// database that way because it cannot create or open the WAL index (PATH-shm) or the WAL,
/// then the URI file:PATH?mode=ro&immutable=1, which needs neither. An immutable connection
/// does not see transactions that are only in PATH-wal: a non-empty PATH-wal is reported on
/// stderr. *IMMUTABLE (if given) says which way was taken.
sqlite3* open_read_only_connection(const std::string& path, bool* immutable = nullptr);

}  // namespace rheo::sql

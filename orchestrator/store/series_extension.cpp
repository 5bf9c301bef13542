// rheosweep_series.so: the `samples` virtual table for any SQLite client (docs/database.md,
// "Time series"): sqlite3 DB -cmd '.load rheosweep_series', Python's
// connection.load_extension(PATH). SQLite finds the entry point from the file name.
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT1

#include "samples_vtab.hpp"

extern "C" {

__attribute__((visibility("default"))) int sqlite3_rheosweepseries_init(
    sqlite3* db, char** error, const sqlite3_api_routines* api) {
  SQLITE_EXTENSION_INIT2(api);
  const int rc = rheo::series::register_samples_module(db);
  if (rc != SQLITE_OK) *error = sqlite3_mprintf("rheosweep_series: %s", sqlite3_errstr(rc));
  return rc;
}
}

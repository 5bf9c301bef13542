#pragma once
// The SQLite C API for the series reader and the `samples` virtual table, which are compiled
// twice: into rheosweep (linked against libsqlite3) and into the loadable extension
// rheosweep_series.so (RHEO_SQLITE_EXTENSION: every call through the pointer table SQLite hands
// the extension when it loads it).
#ifdef RHEO_SQLITE_EXTENSION
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT3
#else
#include <sqlite3.h>
#endif

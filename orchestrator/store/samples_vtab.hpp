#pragma once
// The `samples` virtual table (docs/database.md, "Time series"): the stored series of every job
// as rows (job_id, step, then every column of kSeriesColumns), decoded and with the derived
// columns recomputed on the fly. Filters on job_id and ranges of step are used to read only the
// blocks they need. Registered on every connection the Store opens, and by the loadable
// extension rheosweep_series.so for sqlite3, Python and other SQLite clients.
#include "sqlite_api.hpp"

namespace rheo::series {

/// The module's name, as `CREATE VIRTUAL TABLE samples USING rheosweep_series` names it.
inline constexpr const char* kSamplesModule = "rheosweep_series";

/// True while this thread's samples table declares its columns to SQLite (a read-only
/// connection's authorizer lets that one schema check pass).
bool samples_table_being_declared();

/// Registers the module on DB; returns SQLite's result code.
int register_samples_module(sqlite3* db);

}  // namespace rheo::series

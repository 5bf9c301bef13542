#pragma once
// One copy of a finished job's time series (docs/database.md, "Time series"): once the database
// holds it, the job directory keeps no second full copy.
#include <filesystem>

namespace rheo {

class Store;

/// Called after a job's result and series are committed: removes the worker's series file
/// (SERIES_FILE, a plain file name in JOB_DIR; anything else removes nothing) and replaces
/// log.lammps by log.lammps.zst (written to a temporary, fsynced, renamed; then the text removed).
/// A crash at any point leaves the series in the database and the log in one of the two forms.
/// Problems are logged as warnings; nothing throws.
void retire_recorded_series(const std::filesystem::path& job_dir,
                            const std::filesystem::path& series_file);

/// retire_recorded_series for every job linked to CAMPAIGN_ID whose series is stored but whose
/// directory still has its series file (an orchestrator stopped between the two steps).
/// Returns how many directories it tidied.
int retire_leftover_series(const Store& store, std::int64_t campaign_id);

}  // namespace rheo

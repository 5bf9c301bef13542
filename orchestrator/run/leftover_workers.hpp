#pragma once
// Workers a crashed orchestrator left running on this machine, found in /proc by the JOB.json
// path on their command line, and stopped before their jobs run again.
#include <set>
#include <string>

namespace rheo::run_detail {

/// Kills every process running one of JOB_FILES (with its process group) and waits until they
/// are gone. Throws RunError if some survive 10 s, and before killing anything if one of them
/// belongs to a live orchestrator (a copy of the database, or a database reached by another
/// path, whose jobs are running): that worker is not a leftover.
void kill_leftover_workers(const std::set<std::string>& job_files);

}  // namespace rheo::run_detail

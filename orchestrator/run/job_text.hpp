#pragma once
// Small helpers the parts of `run` share: a job in words for log lines, timestamps, appending
// to a job directory's log files, and what a job's result is checked against.
#include <filesystem>
#include <string>

#include "rheo/result_check.hpp"
#include "rheo/store.hpp"

namespace rheo::run_detail {

/// Appends LINE and a newline to FILE (created if absent); a failure is ignored (logs only).
void append_line(const std::filesystem::path& file, const std::string& line);
/// "P=0.0001 N=300 mu_ext=0.2 r=0".
std::string describe(const JobRow& row);
/// What a result of job JOB_ID (row ROW, directory DIR) is checked against.
ResultExpectation expectation(const std::string& job_id, const std::filesystem::path& dir,
                              const JobRow& row);

}  // namespace rheo::run_detail

#pragma once
// The job-status vocabulary: the one list of a job's states and their names, as stored in the
// database (`jobs.status`, the `runs` view), shown by `rheosweep status` and reported by the
// worker in its `result` event (docs/database.md, docs/worker-protocol.md). Every module that
// writes or reads one of these names goes through this header.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace rheo {

/// A job's state. The five result classifications (done ... not_steady) and `failed` are final
/// for a run; `pending` and `running` are not.
enum class JobStatus {
  pending,
  running,
  done,
  arrested,
  non_simple_shear,
  box_guard,
  not_steady,
  failed
};

/// Every status, in display order (the order of columns in `rheosweep status`).
inline constexpr std::array<JobStatus, 8> kJobStatuses{
    JobStatus::pending,          JobStatus::running,   JobStatus::done,       JobStatus::arrested,
    JobStatus::non_simple_shear, JobStatus::box_guard, JobStatus::not_steady, JobStatus::failed};
inline constexpr std::size_t kJobStatusCount = kJobStatuses.size();

/// The stored name: "pending", "running", "done", "arrested", "non_simple_shear", "box_guard",
/// "not_steady", "failed".
std::string_view job_status_name(JobStatus status);
inline std::string to_string(JobStatus status) {
  return std::string(job_status_name(status));
}
/// The status named NAME, or nullopt for any other text.
std::optional<JobStatus> parse_job_status(std::string_view name);
/// "pending, running, done, arrested, non_simple_shear, box_guard, not_steady or failed" (for
/// messages).
std::string job_status_names();
/// Position of STATUS in kJobStatuses (for arrays of counts).
constexpr std::size_t index_of(JobStatus status) {
  return static_cast<std::size_t>(status);
}

/// done, arrested, non_simple_shear, box_guard, not_steady or failed: the job does not run again
/// in this run.
constexpr bool is_terminal(JobStatus status) {
  return status != JobStatus::pending && status != JobStatus::running;
}
/// done, arrested, non_simple_shear, box_guard or not_steady: the job has a result (a
/// classification).
constexpr bool is_result_status(JobStatus status) {
  return is_terminal(status) && status != JobStatus::failed;
}

}  // namespace rheo

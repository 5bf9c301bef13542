#include "rheo/job_status.hpp"

namespace rheo {
namespace {

constexpr std::array<std::string_view, kJobStatusCount> kNames{
    "pending",          "running",   "done",       "arrested",
    "non_simple_shear", "box_guard", "not_steady", "failed"};

static_assert(index_of(JobStatus::pending) == 0 && index_of(JobStatus::failed) == 7,
              "kNames follows the order of JobStatus");

}  // namespace

std::string_view job_status_name(JobStatus status) {
  const std::size_t i = index_of(status);
  return i < kNames.size() ? kNames[i] : std::string_view("unknown");
}

std::optional<JobStatus> parse_job_status(std::string_view name) {
  for (const JobStatus status : kJobStatuses) {
    if (kNames[index_of(status)] == name) return status;
  }
  return std::nullopt;
}

std::string job_status_names() {
  std::string out;
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (i > 0) out += i + 1 == kNames.size() ? " or " : ", ";
    out += kNames[i];
  }
  return out;
}

}  // namespace rheo

#include "job_text.hpp"

#include <cstdio>
#include <fstream>

namespace rheo::run_detail {
namespace fs = std::filesystem;
using nlohmann::json;

void append_line(const fs::path& file, const std::string& line) {
  std::ofstream out(file, std::ios::app);
  out << line << '\n';
}

std::string describe(const JobRow& row) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "P=%g N=%lld mu_ext=%g r=%d", row.P, static_cast<long long>(row.N),
                row.mu_ext, row.realization);
  return buf;
}

ResultExpectation expectation(const std::string& job_id, const fs::path& dir, const JobRow& row) {
  ResultExpectation e{job_id, dir, std::nullopt};
  const json* interval = nullptr;
  if (row.spec.is_object() && row.spec.contains("run") && row.spec["run"].is_object() &&
      row.spec["run"].contains("sample_interval")) {
    interval = &row.spec["run"]["sample_interval"];
  }
  if (interval && interval->is_number_integer()) e.sample_interval = interval->get<std::int64_t>();
  if (!e.sample_interval) e.sample_interval = RunParams{}.sample_interval;
  return e;
}

}  // namespace rheo::run_detail

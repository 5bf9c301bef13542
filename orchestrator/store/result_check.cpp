#include "rheo/result_check.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string_view>

#include "rheo/job_status.hpp"

namespace rheo {
namespace {

using nlohmann::json;

std::string found(const json& value) {
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

std::string magnitude_text() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", kMaxResultMagnitude);
  return buf;
}

/// "expected ..., found ..." at POINTER.
std::string problem(const std::string& pointer, const std::string& expected, const json& value) {
  return pointer + ": expected " + expected + ", found " + found(value);
}

bool finite_bounded(const json& v) {
  if (!v.is_number()) return false;
  const double x = v.get<double>();
  return std::isfinite(x) && std::abs(x) < kMaxResultMagnitude;
}

/// A JSON integer in [0, 2^63).
bool non_negative_integer(const json& v) {
  if (v.is_number_unsigned()) {
    return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(INT64_MAX);
  }
  if (v.is_number_integer()) return v.get<std::int64_t>() >= 0;
  return false;
}

/// The series check: header, complete last line, last step, row count.
std::optional<std::string> series_problem(const std::filesystem::path& file, std::int64_t steps,
                                          const std::optional<std::int64_t>& interval) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return file.string() + ": the series file is missing";
  std::string line, last;
  std::int64_t rows = 0;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    if (line.empty() || line == "\r") continue;
    ++rows;
    last = line;
  }
  if (header)
    return file.string() + ": empty, expected a header line and " + std::to_string(steps) +
           " steps of samples";
  in.clear();
  in.seekg(-1, std::ios::end);
  char end = 0;
  if (!in.get(end) || end != '\n') {
    return file.string() + ": the last line is cut (no newline at the end of the file)";
  }
  if (rows == 0) {
    if (steps == 0) return std::nullopt;
    return file.string() + ": no samples, expected samples up to step " + std::to_string(steps);
  }
  const std::string first_field = last.substr(0, last.find(','));
  char* stop = nullptr;
  const double last_step = std::strtod(first_field.c_str(), &stop);
  if (stop == first_field.c_str() || static_cast<double>(steps) != last_step) {
    return file.string() + ": last sample at step " + first_field + " of " + std::to_string(rows) +
           " rows, expected the result's steps " + std::to_string(steps) +
           " (the series is truncated or belongs to another run)";
  }
  if (interval && *interval > 0 && rows > steps / *interval + 1) {
    return file.string() + ": " + std::to_string(rows) + " rows, expected at most " +
           std::to_string(steps / *interval + 1) + " for " + std::to_string(steps) +
           " steps sampled every " + std::to_string(*interval);
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> result_problem(const json& result, const ResultExpectation& expected) {
  if (!result.is_object()) return problem("", "a JSON object", result);
  const auto job_id = result.find("job_id");
  if (job_id == result.end())
    return std::string("/job_id: missing, expected \"") + expected.job_id + "\"";
  if (!job_id->is_string() || job_id->get<std::string>() != expected.job_id) {
    return problem("/job_id", "\"" + expected.job_id + "\"", *job_id);
  }
  // A worker's status: a classification (is_result_status) or failed; never pending/running.
  const auto status = result.find("status");
  const auto parsed = status != result.end() && status->is_string()
                          ? parse_job_status(status->get<std::string>())
                          : std::nullopt;
  if (!parsed || !is_terminal(*parsed)) {
    return problem("/status",
                   "one of done, arrested, non_simple_shear, box_guard, not_steady, failed",
                   status == result.end() ? json("(missing)") : *status);
  }
  const bool failed = *parsed == JobStatus::failed;
  const auto steps_it = result.find("steps");
  if (steps_it == result.end() || !non_negative_integer(*steps_it)) {
    if (failed && steps_it == result.end()) return std::nullopt;
    return problem("/steps", "a non-negative integer",
                   steps_it == result.end() ? json("(missing)") : *steps_it);
  }
  const auto steps = steps_it->get<std::int64_t>();
  for (const char* field : {"transient_steps", "steady_samples"}) {
    if (auto it = result.find(field); it != result.end() && !it->is_null()) {
      if (!non_negative_integer(*it)) {
        return problem(std::string("/") + field, "a non-negative integer", *it);
      }
    }
  }
  if (auto it = result.find("transient_steps");
      it != result.end() && it->is_number_integer() && it->get<std::int64_t>() > steps) {
    return problem("/transient_steps", "at most steps (" + std::to_string(steps) + ")", *it);
  }
  for (const char* field : {"time", "strain", "wall_s"}) {
    if (auto it = result.find(field); it != result.end() && !it->is_null()) {
      if (!finite_bounded(*it)) {
        return problem(std::string("/") + field,
                       "a finite number of magnitude < " + magnitude_text(), *it);
      }
      if (std::string_view(field) != "strain" && it->get<double>() < 0) {
        return problem(std::string("/") + field, "a non-negative number", *it);
      }
    }
  }
  if (auto it = result.find("converged"); it != result.end() && !it->is_boolean()) {
    return problem("/converged", "true or false", *it);
  }
  if (auto stats = result.find("stats"); stats != result.end()) {
    if (!stats->is_object()) return problem("/stats", "an object", *stats);
    for (auto s = stats->begin(); s != stats->end(); ++s) {
      const std::string where = "/stats/" + s.key();
      if (s->is_null()) continue;
      if (!s->is_object()) return problem(where, "an object", *s);
      if (auto m = s->find("mean"); m != s->end() && !m->is_null() && !finite_bounded(*m)) {
        return problem(where + "/mean", "a finite number of magnitude < " + magnitude_text(), *m);
      }
      for (const char* field : {"var", "err", "n_eff"}) {
        if (auto v = s->find(field); v != s->end() && !v->is_null()) {
          if (!finite_bounded(*v) || v->get<double>() < 0) {
            return problem(where + "/" + field, "a finite non-negative number", *v);
          }
        }
      }
      if (auto n = s->find("n"); n != s->end() && !n->is_null() && !non_negative_integer(*n)) {
        return problem(where + "/n", "a non-negative integer", *n);
      }
    }
  }
  std::string series_file = "series.csv";
  if (auto it = result.find("series_file"); it != result.end()) {
    if (!it->is_string()) return problem("/series_file", "a file name", *it);
    series_file = it->get<std::string>();
    const std::filesystem::path p(series_file);
    bool escapes = series_file.empty() || p.is_absolute();
    for (const auto& part : p) escapes = escapes || part == "..";
    if (escapes) return problem("/series_file", "a path inside the job directory", *it);
  }
  if (failed) return std::nullopt;
  if (auto p = series_problem(expected.job_dir / series_file, steps, expected.sample_interval)) {
    return "/series_file: " + *p;
  }
  return std::nullopt;
}

}  // namespace rheo

#include "rheo/result_check.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string_view>

namespace rheo {
namespace {

/// X in the shortest form that reads back as X: -1, 0.001, -1e+300.
std::string number_text(double x) {
  if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, x).ptr;
  return {buf, end};
}

/// TEXT as a JSON string (quoted, escaped), cut at 60 characters.
std::string quoted(const std::string& text) {
  std::string json_text =
      nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (json_text.size() > 60) json_text = json_text.substr(0, 57) + "...";
  return json_text;
}

std::string magnitude_text() {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", kMaxResultMagnitude);
  return buf;
}

/// "POINTER: expected EXPECTED, found FOUND".
std::string problem(const std::string& pointer, const std::string& expected,
                    const std::string& found) {
  return pointer + ": expected " + expected + ", found " + found;
}

bool finite_bounded(double x) {
  return std::isfinite(x) && std::abs(x) < kMaxResultMagnitude;
}

/// A finite, bounded VALUE at POINTER (NON_NEGATIVE: and >= 0), or why not.
std::optional<std::string> number_problem(const std::string& pointer,
                                          const std::optional<double>& value, bool non_negative) {
  if (!value) return std::nullopt;
  if (!finite_bounded(*value)) {
    return problem(pointer, "a finite number of magnitude < " + magnitude_text(),
                   number_text(*value));
  }
  if (non_negative && *value < 0) {
    return problem(pointer, "a non-negative number", number_text(*value));
  }
  return std::nullopt;
}

/// A count at POINTER that is not negative, or why not.
std::optional<std::string> count_problem(const std::string& pointer,
                                         const std::optional<std::int64_t>& value) {
  if (value && *value < 0) {
    return problem(pointer, "a non-negative integer", std::to_string(*value));
  }
  return std::nullopt;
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

std::optional<std::string> result_problem(const ResultEvent& result,
                                          const ResultExpectation& expected) {
  if (result.job_id.empty())
    return std::string("/job_id: missing, expected \"") + expected.job_id + "\"";
  if (result.job_id != expected.job_id) {
    return problem("/job_id", "\"" + expected.job_id + "\"", quoted(result.job_id));
  }
  if (auto p = count_problem("/steps", result.steps)) return p;
  if (auto p = count_problem("/transient_steps", result.transient_steps)) return p;
  if (auto p = count_problem("/steady_samples", result.steady_samples)) return p;
  if (result.transient_steps && *result.transient_steps > result.steps) {
    return problem("/transient_steps", "at most steps (" + std::to_string(result.steps) + ")",
                   std::to_string(*result.transient_steps));
  }
  if (auto p = number_problem("/time", result.time, true)) return p;
  if (auto p = number_problem("/strain", result.strain, false)) return p;
  if (auto p = number_problem("/wall_s", result.wall_s, true)) return p;
  for (const auto& [name, stat] : result.stats) {
    const std::string where = "/stats/" + name;
    if (auto p = number_problem(where + "/mean", stat.mean, false)) return p;
    for (const auto& [field, value] : {std::pair{"/var", stat.var}, std::pair{"/err", stat.err},
                                       std::pair{"/n_eff", stat.n_eff}}) {
      if (value && (!finite_bounded(*value) || *value < 0)) {
        return problem(where + field, "a finite non-negative number", number_text(*value));
      }
    }
    if (auto p = count_problem(where + "/n", stat.n)) return p;
  }
  const std::filesystem::path series_file(result.series_file);
  bool escapes = result.series_file.empty() || series_file.is_absolute();
  for (const auto& part : series_file) escapes = escapes || part == "..";
  if (escapes) {
    return problem("/series_file", "a path inside the job directory", quoted(result.series_file));
  }
  if (result.status == Classification::failed) return std::nullopt;
  if (auto p =
          series_problem(expected.job_dir / series_file, result.steps, expected.sample_interval)) {
    return "/series_file: " + *p;
  }
  return std::nullopt;
}

}  // namespace rheo

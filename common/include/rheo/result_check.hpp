#pragma once
// Validation of a worker's decoded result against the job it must belong to, before anything
// of it is recorded (docs/cli.md, "Failure behaviour"). A worker that is buggy, killed half-way
// or replaced by something else can hand over a result that is not one: no job id, negative
// counts, a mean of -1e300, a series.csv cut at a line boundary. Such a result must fail its
// attempt with the reason, and nothing of it may enter the `results` table. The JSON types
// are decode_result_event's to check (rheo/result_event.hpp); this judges the values.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "rheo/result_event.hpp"

namespace rheo {

/// Largest magnitude accepted for any statistic or run quantity; real values are O(1e3).
inline constexpr double kMaxResultMagnitude = 1e100;

/// What a result is checked against: the job it must belong to, and where its series lives.
struct ResultExpectation {
  std::string job_id;
  std::filesystem::path job_dir;
  /// run.sample_interval of the job's specification, when known: bounds the row count.
  std::optional<std::int64_t> sample_interval;
};

/// Why RESULT is not a result of the job EXPECTED describes, or nullopt if it is acceptable.
/// The reason names the field as a JSON pointer and says what was expected and what was found,
/// e.g. "/stats/mu/mean: expected a finite number of magnitude < 1e+100, found -1e+300".
/// Checked: the job_id is present and equal; steps, transient_steps, steady_samples are
/// non-negative (transient_steps <= steps); time, strain, wall_s are finite and bounded, time
/// and wall_s non-negative; every statistic's mean is null or finite and bounded, its var, err,
/// n, n_eff null or non-negative (and finite); series_file is a relative path inside the job
/// directory. For a status other than failed also the series file: it exists, has a header,
/// ends with a newline (not cut inside a line), and its last step equals `steps` (not cut at a
/// line boundary); with a sample interval K, at most steps / K + 1 rows. Never throws.
std::optional<std::string> result_problem(const ResultEvent& result,
                                          const ResultExpectation& expected);

}  // namespace rheo

#pragma once
// Steady-state analysis of time series: streaming moments, Flyvbjerg-Petersen block
// averaging with plateau detection, and transient detection. Pure logic, no I/O.
// Memory of every accumulator is O(log n) or O(fixed bins), never O(n).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

namespace rheo {

/// Welford mean/variance accumulator.
class RunningMoments {
 public:
  void add(double x);
  std::int64_t count() const { return n_; }
  double mean() const;
  double variance() const;  ///< population variance (1/n), the paper's Delta; NaN if n == 0
  nlohmann::json to_json() const;
  static RunningMoments from_json(const nlohmann::json& j);

 private:
  std::int64_t n_ = 0;
  double mean_ = 0, m2_ = 0;
};

/// One blocking level of Flyvbjerg-Petersen: block size 2^level samples.
struct BlockingLevel {
  int level = 0;
  std::int64_t blocks = 0;  ///< number of blocks at this level
  double error = 0;         ///< standard error of the mean estimated at this level
  double error_of_error = 0;///< its own uncertainty error / sqrt(2 (blocks - 1))
};

/// Streaming Flyvbjerg-Petersen: feed samples one by one; O(log n) memory.
class BlockAverager {
 public:
  void add(double x);
  std::int64_t count() const;
  double mean() const;
  double variance() const;  ///< population variance of the samples
  std::vector<BlockingLevel> levels() const;  ///< levels with at least 2 blocks
  nlohmann::json to_json() const;
  static BlockAverager from_json(const nlohmann::json& j);

 private:
  struct Level {
    std::int64_t n = 0;
    double sum = 0, sum_sq = 0;
    bool has_pending = false;
    double pending = 0;
  };
  std::vector<Level> levels_;
  RunningMoments moments_;
};

/// Result of plateau detection on blocking levels.
struct PlateauResult {
  bool found = false;
  double error = 0;       ///< standard error of the mean at the plateau (or the largest
                          ///< trustworthy level's error when !found)
  int level = -1;         ///< first level of the plateau
  double n_effective = 0; ///< effective independent samples: variance / error^2
};

/// Plateau: the first LEVELS_REQUIRED consecutive levels (each with >= MIN_BLOCKS blocks) whose
/// errors agree within their error bars or within relative TOLERANCE of each other.
PlateauResult detect_plateau(const std::vector<BlockingLevel>& levels, double variance,
                             int levels_required, double tolerance, std::int64_t min_blocks = 16);

/// Fixed-memory coarse view of a whole series: at most `capacity` bins, each the mean of 2^k
/// consecutive samples (k grows as the series grows by pairwise merging).
class CoarseSeries {
 public:
  explicit CoarseSeries(std::size_t capacity = 1024);
  void add(double x);
  std::int64_t count() const { return total_; }
  std::int64_t bin_width() const { return width_; }
  const std::vector<double>& bins() const { return bins_; }  ///< completed bins only
  nlohmann::json to_json() const;
  static CoarseSeries from_json(const nlohmann::json& j);

 private:
  std::size_t capacity_;
  std::int64_t width_ = 1;
  std::int64_t total_ = 0;
  std::vector<double> bins_;
  double partial_sum_ = 0;
  std::int64_t partial_n_ = 0;
};

/// Transient end by MSER (White 1997) on batch means: the truncation point d minimising
/// var(x[d..]) / (n - d)^2, searched over the first half. Returns the index of the first
/// steady sample (in units of the input vector), or nullopt if the series is too short
/// (< 8 values) or the minimum sits at the end of the search window (still drifting).
std::optional<std::size_t> mser_transient_end(const std::vector<double>& values);

/// Statistics of one observable over the steady part of a run.
struct SteadyStats {
  double mean = 0;
  double variance = 0;     ///< population variance: the paper's fluctuation Delta
  double std_error = 0;    ///< from the blocking plateau (or best estimate if none)
  std::int64_t samples = 0;
  double n_effective = 0;
  bool plateau = false;    ///< whether the blocking errors reached a plateau
  nlohmann::json to_json() const;  ///< {"mean","var","err","n","n_eff","plateau"}
};

/// Full analysis of a finished (in-memory) series, used by tests and by the worker's final
/// pass over the series file: finds the transient on the coarse series of the KEY values and
/// computes statistics of VALUES over the steady part.
SteadyStats steady_stats(const std::vector<double>& values, std::size_t first_steady,
                         int plateau_levels, double tolerance);

}  // namespace rheo

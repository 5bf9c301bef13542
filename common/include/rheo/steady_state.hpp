#pragma once
// Steady-state analysis of time series: streaming moments, Flyvbjerg-Petersen block
// averaging with plateau detection, and transient detection. Pure logic, no I/O.
// Memory of every accumulator is O(log n) or O(fixed bins), never O(n).
//
// Checkpointing: every accumulator has to_json()/from_json(); from_json(to_json(x)) (also
// through dump() and parse()) holds exactly the same state as x, so feeding both the same
// further samples gives bit-identical results. from_json throws std::invalid_argument with
// context ("BlockAverager JSON: /levels/2: ...") on malformed input.
//
// Non-finite samples (NaN, inf; e.g. mu while gdot = 0) are not added: add() skips them and
// counts them in skipped(), so one bad sample never poisons a run's statistics.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

namespace rheo {

/// Welford mean/variance accumulator.
class RunningMoments {
 public:
  void add(double x);
  std::int64_t count() const { return n_; }
  std::int64_t skipped() const { return skipped_; }  ///< non-finite samples not added
  double mean() const;                               ///< NaN if n == 0
  double variance() const;         ///< population variance (1/n), the paper's Delta; NaN if n == 0
  nlohmann::json to_json() const;  ///< {"n","mean","m2","skipped"}
  static RunningMoments from_json(const nlohmann::json& j);

 private:
  std::int64_t n_ = 0;
  std::int64_t skipped_ = 0;
  double mean_ = 0, m2_ = 0;
};

/// One blocking level of Flyvbjerg-Petersen: block size 2^level samples.
struct BlockingLevel {
  int level = 0;
  std::int64_t blocks = 0;    ///< number of complete blocks at this level
  double error = 0;           ///< standard error of the mean estimated at this level:
                              ///< sqrt(c0 / (blocks - 1)), c0 = population variance of the
                              ///< block means
  double error_of_error = 0;  ///< its own uncertainty error / sqrt(2 (blocks - 1))
};

/// Streaming Flyvbjerg-Petersen: feed samples one by one; O(log n) memory. Level k holds
/// Welford moments of the means of consecutive, non-overlapping blocks of 2^k samples
/// (samples counted from the first one added), plus the one block mean waiting for its pair.
class BlockAverager {
 public:
  void add(double x);
  std::int64_t count() const;                 ///< samples added (non-finite ones excluded)
  std::int64_t skipped() const;               ///< non-finite samples skipped
  double mean() const;                        ///< mean of all samples; NaN if none
  double variance() const;                    ///< population variance of the samples; NaN if none
  std::vector<BlockingLevel> levels() const;  ///< levels with at least 2 blocks, level order
  nlohmann::json to_json() const;
  static BlockAverager from_json(const nlohmann::json& j);

 private:
  struct Level {
    std::int64_t n = 0;  ///< block means seen at this level
    double mean = 0, m2 = 0;
    bool has_pending = false;
    double pending = 0;
  };
  void add_to_level(std::size_t level, double x);
  std::vector<Level> levels_;
  RunningMoments moments_;
};

/// Result of plateau detection on blocking levels.
struct PlateauResult {
  bool found = false;
  double error = 0;        ///< standard error of the mean at the plateau: the error of the
                           ///< plateau window's last (largest-block) level. When !found: the
                           ///< largest error among levels with >= min_blocks blocks (a lower
                           ///< bound), else that of the deepest level given, else NaN.
  int level = -1;          ///< first level of the plateau window; -1 when !found
  double n_effective = 0;  ///< effective independent samples: variance / error^2 (NaN if
                           ///< error is 0 or NaN)
};

/// Plateau: the first window of LEVELS_REQUIRED consecutive levels (each with >= MIN_BLOCKS
/// blocks) in which every pair of levels j, k agrees: their error bars overlap
/// (|e_j - e_k| <= ee_j + ee_k) or they are within relative TOLERANCE
/// (|e_j - e_k| <= tolerance * max(e_j, e_k)). LEVELS are as returned by
/// BlockAverager::levels(); VARIANCE is the population variance of the samples (for
/// n_effective). levels_required < 2 is treated as 2.
PlateauResult detect_plateau(const std::vector<BlockingLevel>& levels, double variance,
                             int levels_required, double tolerance, std::int64_t min_blocks = 16);

/// Fixed-memory coarse view of a whole series: at most `capacity` bins, each the mean of 2^k
/// consecutive samples (k grows as the series grows by pairwise merging). Bin i covers
/// samples [i * bin_width(), (i + 1) * bin_width()). Non-finite samples are skipped (not
/// counted), like the other accumulators.
class CoarseSeries {
 public:
  /// Throws std::invalid_argument unless capacity is even and >= 8.
  explicit CoarseSeries(std::size_t capacity = 1024);
  void add(double x);
  std::int64_t count() const { return total_; }  ///< samples added
  std::int64_t bin_width() const { return width_; }
  std::size_t capacity() const { return capacity_; }
  const std::vector<double>& bins() const { return bins_; }  ///< completed bins only
  /// First sample index covered by bin I (I * bin_width()).
  std::int64_t bin_start(std::size_t i) const { return static_cast<std::int64_t>(i) * width_; }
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
/// MSER(d) = sum_{i >= d} (x_i - mean(x[d..]))^2 / (n - d)^2, searched over d in [0, n/2].
/// Returns the index of the first steady value (in units of the input vector; for
/// CoarseSeries bins map it back with bin_start()), or nullopt if the series is too short
/// (< 8 values) or the minimum sits at the end of the search window (still drifting).
std::optional<std::size_t> mser_transient_end(const std::vector<double>& values);

/// Statistics of one observable over the steady part of a run.
struct SteadyStats {
  double mean = 0;
  double variance = 0;   ///< population variance: the paper's fluctuation Delta
  double std_error = 0;  ///< from the blocking plateau (or best estimate if none)
  std::int64_t samples = 0;
  double n_effective = 0;
  bool plateau = false;            ///< whether the blocking errors reached a plateau
  nlohmann::json to_json() const;  ///< {"mean","var","err","n","n_eff","plateau"}; NaN -> null
};

/// Statistics of VALUES[first_steady..] (a finished, in-memory series, e.g. the worker's
/// final pass over its series file): mean and variance over the steady part, std_error and
/// n_effective from detect_plateau(levels, variance, plateau_levels, tolerance, min_blocks).
/// Non-finite values are skipped. first_steady >= size gives samples = 0 and NaN statistics.
SteadyStats steady_stats(const std::vector<double>& values, std::size_t first_steady,
                         int plateau_levels, double tolerance, std::int64_t min_blocks = 16);

/// Statistics from accumulated blocking (e.g. a BlockAverager fed from the steady start).
SteadyStats steady_stats(const BlockAverager& steady_part, int plateau_levels, double tolerance,
                         std::int64_t min_blocks = 16);

/// On-line convergence check of one key observable from its CoarseSeries alone (bounded
/// memory, so it can run at every progress report):
///   1. transient end = mser_transient_end(bins) mapped to a sample index;
///   2. blocking of the steady bins (bins after the transient end; level 0 = one bin);
///   3. converged = transient found && plateau found && steady samples >= transient samples
///      (the paper: run at steady state at least as long as the transient).
/// Because bins are already means of bin_width() samples, the plateau is found on block
/// sizes of bin_width() samples and more; std_error is the standard error of the steady mean.
struct ConvergenceCheck {
  bool transient_found = false;     ///< MSER found a truncation point
  std::int64_t transient_end = 0;   ///< first steady sample index (when found)
  std::int64_t steady_samples = 0;  ///< samples in complete bins after transient_end
  PlateauResult plateau;            ///< on the steady bins (n_effective counts bins)
  double steady_mean = 0;           ///< mean of the steady bins (NaN if none)
  bool converged = false;
};
ConvergenceCheck check_convergence(const CoarseSeries& series, int plateau_levels, double tolerance,
                                   std::int64_t min_blocks = 16);

}  // namespace rheo

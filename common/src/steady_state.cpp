#include "rheo/steady_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rheo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// JSON has no NaN/inf: nlohmann writes them as null. Read null back as NaN.
nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

double read_double(const nlohmann::json& j, const char* key) {
  const auto& v = j.at(key);
  if (v.is_null()) return kNaN;
  if (!v.is_number()) throw std::invalid_argument(std::string("/") + key + ": must be a number");
  return v.get<double>();
}

std::int64_t read_count(const nlohmann::json& j, const char* key) {
  const auto& v = j.at(key);
  if (!v.is_number_integer())
    throw std::invalid_argument(std::string("/") + key + ": must be an integer");
  const auto n = v.get<std::int64_t>();
  if (n < 0)
    throw std::invalid_argument(std::string("/") + key + ": must be >= 0, found " +
                                std::to_string(n));
  return n;
}

/// Runs PARSE, turning any failure into std::invalid_argument prefixed with WHAT.
template <typename F>
auto with_context(const char* what, F&& parse) {
  try {
    return parse();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string(what) + " JSON: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(what) + " JSON: " + e.what());
  }
}

}  // namespace

// ---------------------------------------------------------------- RunningMoments

void RunningMoments::add(double x) {
  if (!std::isfinite(x)) {
    ++skipped_;
    return;
  }
  ++n_;
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (x - mean_);
}

double RunningMoments::mean() const {
  return n_ == 0 ? kNaN : mean_;
}

double RunningMoments::variance() const {
  return n_ == 0 ? kNaN : m2_ / static_cast<double>(n_);
}

nlohmann::json RunningMoments::to_json() const {
  return {{"n", n_}, {"mean", mean_}, {"m2", m2_}, {"skipped", skipped_}};
}

RunningMoments RunningMoments::from_json(const nlohmann::json& j) {
  return with_context("RunningMoments", [&] {
    if (!j.is_object()) throw std::invalid_argument("must be an object");
    RunningMoments m;
    m.n_ = read_count(j, "n");
    m.mean_ = read_double(j, "mean");
    m.m2_ = read_double(j, "m2");
    m.skipped_ = j.contains("skipped") ? read_count(j, "skipped") : 0;
    if (!std::isfinite(m.mean_) || !std::isfinite(m.m2_) || m.m2_ < 0)
      throw std::invalid_argument("/mean, /m2: must be finite with m2 >= 0");
    return m;
  });
}

// ---------------------------------------------------------------- BlockAverager

void BlockAverager::add(double x) {
  moments_.add(x);
  if (!std::isfinite(x)) return;
  add_to_level(0, x);
}

void BlockAverager::add_to_level(std::size_t level, double x) {
  // Iterative rather than recursive: pair block means upward while a partner is pending.
  for (;;) {
    if (level == levels_.size()) levels_.emplace_back();
    Level& l = levels_[level];
    ++l.n;
    const double delta = x - l.mean;
    l.mean += delta / static_cast<double>(l.n);
    l.m2 += delta * (x - l.mean);
    if (!l.has_pending) {
      l.has_pending = true;
      l.pending = x;
      return;
    }
    x = (l.pending + x) / 2;
    l.has_pending = false;
    l.pending = 0;
    ++level;
  }
}

std::int64_t BlockAverager::count() const {
  return moments_.count();
}
std::int64_t BlockAverager::skipped() const {
  return moments_.skipped();
}
double BlockAverager::mean() const {
  return moments_.mean();
}
double BlockAverager::variance() const {
  return moments_.variance();
}

std::vector<BlockingLevel> BlockAverager::levels() const {
  std::vector<BlockingLevel> out;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    const Level& l = levels_[k];
    if (l.n < 2) break;
    const double n = static_cast<double>(l.n);
    BlockingLevel b;
    b.level = static_cast<int>(k);
    b.blocks = l.n;
    b.error = std::sqrt(l.m2 / n / (n - 1));
    b.error_of_error = b.error / std::sqrt(2 * (n - 1));
    out.push_back(b);
  }
  return out;
}

nlohmann::json BlockAverager::to_json() const {
  nlohmann::json levels = nlohmann::json::array();
  for (const Level& l : levels_) {
    nlohmann::json jl = {{"n", l.n}, {"mean", l.mean}, {"m2", l.m2}};
    jl["pending"] = l.has_pending ? nlohmann::json(l.pending) : nlohmann::json(nullptr);
    levels.push_back(std::move(jl));
  }
  return {{"moments", moments_.to_json()}, {"levels", std::move(levels)}};
}

BlockAverager BlockAverager::from_json(const nlohmann::json& j) {
  return with_context("BlockAverager", [&] {
    if (!j.is_object()) throw std::invalid_argument("must be an object");
    BlockAverager b;
    b.moments_ = RunningMoments::from_json(j.at("moments"));
    const auto& levels = j.at("levels");
    if (!levels.is_array()) throw std::invalid_argument("/levels: must be an array");
    for (std::size_t k = 0; k < levels.size(); ++k) {
      const auto& jl = levels[k];
      try {
        if (!jl.is_object()) throw std::invalid_argument("must be an object");
        Level l;
        l.n = read_count(jl, "n");
        l.mean = read_double(jl, "mean");
        l.m2 = read_double(jl, "m2");
        const auto& pending = jl.at("pending");
        l.has_pending = !pending.is_null();
        if (l.has_pending) l.pending = read_double(jl, "pending");
        if (!std::isfinite(l.mean) || !std::isfinite(l.m2) || l.m2 < 0 ||
            (l.has_pending && !std::isfinite(l.pending)))
          throw std::invalid_argument("mean, m2, pending must be finite with m2 >= 0");
        if (l.has_pending != (l.n % 2 == 1))
          throw std::invalid_argument("pending must be present exactly when n is odd");
        b.levels_.push_back(l);
      } catch (const nlohmann::json::exception& e) {
        throw std::invalid_argument("/levels/" + std::to_string(k) + ": " + e.what());
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("/levels/" + std::to_string(k) + ": " + e.what());
      }
    }
    const std::int64_t level0 = b.levels_.empty() ? 0 : b.levels_[0].n;
    if (level0 != b.moments_.count())
      throw std::invalid_argument("/levels/0/n (" + std::to_string(level0) +
                                  ") must equal /moments/n (" + std::to_string(b.moments_.count()) +
                                  ")");
    return b;
  });
}

// ---------------------------------------------------------------- plateau

PlateauResult detect_plateau(const std::vector<BlockingLevel>& levels, double variance,
                             int levels_required, double tolerance, std::int64_t min_blocks) {
  const std::size_t window = static_cast<std::size_t>(std::max(levels_required, 2));
  std::vector<BlockingLevel> usable;
  for (const auto& l : levels)
    if (l.blocks >= min_blocks && l.blocks >= 2) usable.push_back(l);

  auto agree = [&](const BlockingLevel& a, const BlockingLevel& b) {
    const double diff = std::abs(a.error - b.error);
    return diff <= a.error_of_error + b.error_of_error ||
           diff <= tolerance * std::max(a.error, b.error);
  };
  auto finish = [&](PlateauResult r) {
    r.n_effective = (r.error > 0 && std::isfinite(r.error)) ? variance / (r.error * r.error) : kNaN;
    return r;
  };

  PlateauResult result;
  for (std::size_t start = 0; start + window <= usable.size(); ++start) {
    // Levels must be consecutive in the blocking hierarchy.
    if (usable[start + window - 1].level - usable[start].level != static_cast<int>(window) - 1)
      continue;
    bool ok = true;
    for (std::size_t i = start; ok && i < start + window; ++i)
      for (std::size_t k = i + 1; ok && k < start + window; ++k) ok = agree(usable[i], usable[k]);
    if (ok) {
      result.found = true;
      result.level = usable[start].level;
      result.error = usable[start + window - 1].error;
      return finish(result);
    }
  }
  if (!usable.empty()) {
    double largest = 0;
    for (const auto& l : usable) largest = std::max(largest, l.error);
    result.error = largest;
  } else if (!levels.empty()) {
    result.error = levels.back().error;
  } else {
    result.error = kNaN;
  }
  return finish(result);
}

// ---------------------------------------------------------------- CoarseSeries

CoarseSeries::CoarseSeries(std::size_t capacity) : capacity_(capacity) {
  if (capacity < 8 || capacity % 2 != 0)
    throw std::invalid_argument("CoarseSeries: capacity must be even and >= 8, found " +
                                std::to_string(capacity));
  bins_.reserve(capacity);
}

void CoarseSeries::add(double x) {
  if (!std::isfinite(x)) return;
  ++total_;
  partial_sum_ += x;
  ++partial_n_;
  if (partial_n_ < width_) return;
  bins_.push_back(partial_sum_ / static_cast<double>(width_));
  partial_sum_ = 0;
  partial_n_ = 0;
  if (bins_.size() < capacity_) return;
  for (std::size_t i = 0; i < capacity_ / 2; ++i) bins_[i] = (bins_[2 * i] + bins_[2 * i + 1]) / 2;
  bins_.resize(capacity_ / 2);
  width_ *= 2;
}

nlohmann::json CoarseSeries::to_json() const {
  return {
      {"capacity", capacity_},       {"width", width_},        {"total", total_}, {"bins", bins_},
      {"partial_sum", partial_sum_}, {"partial_n", partial_n_}};
}

CoarseSeries CoarseSeries::from_json(const nlohmann::json& j) {
  return with_context("CoarseSeries", [&] {
    if (!j.is_object()) throw std::invalid_argument("must be an object");
    CoarseSeries s(static_cast<std::size_t>(read_count(j, "capacity")));
    s.width_ = read_count(j, "width");
    s.total_ = read_count(j, "total");
    s.partial_sum_ = read_double(j, "partial_sum");
    s.partial_n_ = read_count(j, "partial_n");
    const auto& bins = j.at("bins");
    if (!bins.is_array()) throw std::invalid_argument("/bins: must be an array");
    for (std::size_t i = 0; i < bins.size(); ++i) {
      if (!bins[i].is_number())
        throw std::invalid_argument("/bins/" + std::to_string(i) + ": must be a number");
      s.bins_.push_back(bins[i].get<double>());
    }
    if (s.width_ < 1 || (s.width_ & (s.width_ - 1)) != 0)
      throw std::invalid_argument("/width: must be a power of 2, found " +
                                  std::to_string(s.width_));
    if (s.bins_.size() >= s.capacity_)
      throw std::invalid_argument("/bins: must hold fewer than capacity values");
    if (s.partial_n_ >= s.width_ || !std::isfinite(s.partial_sum_))
      throw std::invalid_argument("/partial_n: must be < width with a finite partial_sum");
    if (s.total_ != static_cast<std::int64_t>(s.bins_.size()) * s.width_ + s.partial_n_)
      throw std::invalid_argument("/total: must equal bins * width + partial_n");
    return s;
  });
}

// ---------------------------------------------------------------- MSER

std::optional<std::size_t> mser_transient_end(const std::vector<double>& values) {
  const std::size_t n = values.size();
  if (n < 8) return std::nullopt;
  const std::size_t last = n / 2;
  // Backward Welford: after adding values[d..n-1], m2 is their sum of squared deviations.
  double mean = 0, m2 = 0;
  std::size_t count = 0;
  std::vector<double> score(last + 1);
  for (std::size_t d = n; d-- > 0;) {
    ++count;
    const double delta = values[d] - mean;
    mean += delta / static_cast<double>(count);
    m2 += delta * (values[d] - mean);
    if (d <= last) score[d] = m2 / (static_cast<double>(count) * static_cast<double>(count));
  }
  const auto best =
      static_cast<std::size_t>(std::min_element(score.begin(), score.end()) - score.begin());
  if (best == last) return std::nullopt;
  return best;
}

// ---------------------------------------------------------------- SteadyStats

nlohmann::json SteadyStats::to_json() const {
  return {{"mean", number_or_null(mean)},         {"var", number_or_null(variance)},
          {"err", number_or_null(std_error)},     {"n", samples},
          {"n_eff", number_or_null(n_effective)}, {"plateau", plateau}};
}

SteadyStats steady_stats(const BlockAverager& steady_part, int plateau_levels, double tolerance,
                         std::int64_t min_blocks) {
  SteadyStats s;
  s.samples = steady_part.count();
  s.mean = steady_part.mean();
  s.variance = steady_part.variance();
  if (s.samples == 0) {
    s.std_error = s.n_effective = kNaN;
    return s;
  }
  const PlateauResult p =
      detect_plateau(steady_part.levels(), s.variance, plateau_levels, tolerance, min_blocks);
  s.std_error = p.error;
  s.n_effective = p.n_effective;
  s.plateau = p.found;
  return s;
}

SteadyStats steady_stats(const std::vector<double>& values, std::size_t first_steady,
                         int plateau_levels, double tolerance, std::int64_t min_blocks) {
  BlockAverager blocking;
  for (std::size_t i = first_steady; i < values.size(); ++i) blocking.add(values[i]);
  return steady_stats(blocking, plateau_levels, tolerance, min_blocks);
}

// ---------------------------------------------------------------- convergence

ConvergenceCheck check_convergence(const CoarseSeries& series, int plateau_levels, double tolerance,
                                   std::int64_t min_blocks) {
  ConvergenceCheck c;
  c.steady_mean = kNaN;
  c.plateau.error = kNaN;
  c.plateau.n_effective = kNaN;
  const auto& bins = series.bins();
  const auto end = mser_transient_end(bins);
  if (!end) return c;
  c.transient_found = true;
  c.transient_end = series.bin_start(*end);
  BlockAverager blocking;
  for (std::size_t i = *end; i < bins.size(); ++i) blocking.add(bins[i]);
  c.steady_samples = static_cast<std::int64_t>(bins.size() - *end) * series.bin_width();
  c.steady_mean = blocking.mean();
  c.plateau =
      detect_plateau(blocking.levels(), blocking.variance(), plateau_levels, tolerance, min_blocks);
  // n_effective in units of samples rather than bins would need the sample variance, which
  // the coarse view does not keep; report it in bins.
  c.converged = c.plateau.found && c.steady_samples >= c.transient_end;
  return c;
}

}  // namespace rheo

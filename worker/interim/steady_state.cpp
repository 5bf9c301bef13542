#include "rheo/steady_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rheo {

void RunningMoments::add(double x) {
  ++n_;
  const double delta = x - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (x - mean_);
}
double RunningMoments::mean() const {
  return n_ > 0 ? mean_ : std::numeric_limits<double>::quiet_NaN();
}
double RunningMoments::variance() const {
  return n_ > 0 ? m2_ / static_cast<double>(n_) : std::numeric_limits<double>::quiet_NaN();
}
nlohmann::json RunningMoments::to_json() const { return {{"n", n_}, {"mean", mean_}, {"m2", m2_}}; }
RunningMoments RunningMoments::from_json(const nlohmann::json& j) {
  RunningMoments m;
  m.n_ = j.at("n").get<std::int64_t>();
  m.mean_ = j.at("mean").get<double>();
  m.m2_ = j.at("m2").get<double>();
  return m;
}

void BlockAverager::add(double x) {
  moments_.add(x);
  double value = x;
  for (std::size_t level = 0;; ++level) {
    if (levels_.size() <= level) levels_.emplace_back();
    Level& l = levels_[level];
    ++l.n;
    l.sum += value;
    l.sum_sq += value * value;
    if (!l.has_pending) {
      l.has_pending = true;
      l.pending = value;
      return;
    }
    value = 0.5 * (l.pending + value);
    l.has_pending = false;
  }
}
std::int64_t BlockAverager::count() const { return moments_.count(); }
double BlockAverager::mean() const { return moments_.mean(); }
double BlockAverager::variance() const { return moments_.variance(); }
std::vector<BlockingLevel> BlockAverager::levels() const {
  std::vector<BlockingLevel> out;
  for (std::size_t i = 0; i < levels_.size(); ++i) {
    const Level& l = levels_[i];
    if (l.n < 2) continue;
    const double n = static_cast<double>(l.n);
    const double mean = l.sum / n;
    const double var = std::max(0.0, l.sum_sq / n - mean * mean);
    BlockingLevel b;
    b.level = static_cast<int>(i);
    b.blocks = l.n;
    b.error = std::sqrt(var / (n - 1));
    b.error_of_error = b.error / std::sqrt(2 * (n - 1));
    out.push_back(b);
  }
  return out;
}
nlohmann::json BlockAverager::to_json() const {
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : levels_) {
    levels.push_back({{"n", l.n}, {"sum", l.sum}, {"sum_sq", l.sum_sq},
                      {"has_pending", l.has_pending}, {"pending", l.pending}});
  }
  return {{"levels", levels}, {"moments", moments_.to_json()}};
}
BlockAverager BlockAverager::from_json(const nlohmann::json& j) {
  BlockAverager b;
  for (const auto& l : j.at("levels")) {
    b.levels_.push_back(Level{l.at("n").get<std::int64_t>(), l.at("sum").get<double>(),
                              l.at("sum_sq").get<double>(), l.at("has_pending").get<bool>(),
                              l.at("pending").get<double>()});
  }
  b.moments_ = RunningMoments::from_json(j.at("moments"));
  return b;
}

PlateauResult detect_plateau(const std::vector<BlockingLevel>& levels, double variance,
                             int levels_required, double tolerance, std::int64_t min_blocks) {
  PlateauResult r;
  std::vector<BlockingLevel> usable;
  for (const auto& l : levels)
    if (l.blocks >= min_blocks) usable.push_back(l);
  if (usable.empty()) {
    if (!levels.empty()) r.error = levels.front().error;
  } else {
    r.error = 0;
    for (const auto& l : usable) r.error = std::max(r.error, l.error);
    const auto need = static_cast<std::size_t>(std::max(1, levels_required));
    for (std::size_t i = 0; i + need <= usable.size(); ++i) {
      bool agree = true;
      double top = 0;
      for (std::size_t j = i; j < i + need && agree; ++j) {
        top = std::max(top, usable[j].error);
        for (std::size_t k = j + 1; k < i + need; ++k) {
          const double diff = std::fabs(usable[j].error - usable[k].error);
          const double bars = usable[j].error_of_error + usable[k].error_of_error;
          const double rel = tolerance * std::max(usable[j].error, usable[k].error);
          if (diff > bars && diff > rel) agree = false;
        }
      }
      if (agree) {
        r.found = true;
        r.level = usable[i].level;
        r.error = top;
        break;
      }
    }
  }
  r.n_effective = r.error > 0 ? variance / (r.error * r.error) : 0;
  return r;
}

CoarseSeries::CoarseSeries(std::size_t capacity) : capacity_(std::max<std::size_t>(capacity, 2)) {}
void CoarseSeries::add(double x) {
  ++total_;
  partial_sum_ += x;
  ++partial_n_;
  if (partial_n_ < width_) return;
  bins_.push_back(partial_sum_ / static_cast<double>(partial_n_));
  partial_sum_ = 0;
  partial_n_ = 0;
  if (bins_.size() >= capacity_) {
    std::vector<double> merged;
    for (std::size_t i = 0; i + 1 < bins_.size(); i += 2) merged.push_back(0.5 * (bins_[i] + bins_[i + 1]));
    if (bins_.size() % 2 == 1) {
      partial_sum_ = bins_.back() * static_cast<double>(width_);
      partial_n_ = width_;
    }
    bins_ = std::move(merged);
    width_ *= 2;
  }
}
nlohmann::json CoarseSeries::to_json() const {
  return {{"capacity", capacity_}, {"width", width_}, {"total", total_}, {"bins", bins_},
          {"partial_sum", partial_sum_}, {"partial_n", partial_n_}};
}
CoarseSeries CoarseSeries::from_json(const nlohmann::json& j) {
  CoarseSeries c(j.at("capacity").get<std::size_t>());
  c.width_ = j.at("width").get<std::int64_t>();
  c.total_ = j.at("total").get<std::int64_t>();
  c.bins_ = j.at("bins").get<std::vector<double>>();
  c.partial_sum_ = j.at("partial_sum").get<double>();
  c.partial_n_ = j.at("partial_n").get<std::int64_t>();
  return c;
}

std::optional<std::size_t> mser_transient_end(const std::vector<double>& values) {
  const std::size_t n = values.size();
  if (n < 8) return std::nullopt;
  std::vector<double> sum(n + 1, 0), sum_sq(n + 1, 0);
  for (std::size_t i = n; i-- > 0;) {
    sum[i] = sum[i + 1] + values[i];
    sum_sq[i] = sum_sq[i + 1] + values[i] * values[i];
  }
  const std::size_t limit = n / 2;
  std::size_t best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  for (std::size_t d = 0; d <= limit; ++d) {
    const double m = static_cast<double>(n - d);
    const double ss = sum_sq[d] - sum[d] * sum[d] / m;
    const double stat = ss / (m * m);
    if (stat < best_value) {
      best_value = stat;
      best = d;
    }
  }
  if (best >= limit) return std::nullopt;
  return best;
}

nlohmann::json SteadyStats::to_json() const {
  return {{"mean", mean}, {"var", variance}, {"err", std_error},
          {"n", samples}, {"n_eff", n_effective}, {"plateau", plateau}};
}

SteadyStats steady_stats(const std::vector<double>& values, std::size_t first_steady,
                         int plateau_levels, double tolerance) {
  BlockAverager b;
  for (std::size_t i = first_steady; i < values.size(); ++i) b.add(values[i]);
  SteadyStats s;
  s.samples = b.count();
  s.mean = b.mean();
  s.variance = b.variance();
  const PlateauResult p = detect_plateau(b.levels(), s.variance, plateau_levels, tolerance);
  s.std_error = p.error;
  s.n_effective = p.n_effective;
  s.plateau = p.found;
  return s;
}

}  // namespace rheo

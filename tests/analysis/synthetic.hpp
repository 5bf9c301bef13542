#pragma once
// Synthetic power-law data for the analysis tests.
#include <cmath>
#include <random>
#include <vector>

#include "rheo/analysis.hpp"

namespace rheo::test {

inline std::vector<double> log_spaced(double lo, double hi, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k)
    v[static_cast<std::size_t>(k)] =
        std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * k / (n - 1));
  return v;
}

inline std::vector<double> power_law(const std::vector<double>& x, double c, double A, double alpha,
                                     Sign sign) {
  std::vector<double> y;
  const double s = sign == Sign::plus ? 1.0 : -1.0;
  y.reserve(x.size());
  for (double xi : x) y.push_back(c + s * A * std::pow(xi, alpha));
  return y;
}

inline void add_noise(std::vector<double>& y, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, sigma);
  for (double& v : y) v += gauss(rng);
}

}  // namespace rheo::test

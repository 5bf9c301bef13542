#pragma once
// `rheosweep fit` and `rheosweep plot`: the rheology of a database's `points` view.
#include <filesystem>
#include <optional>
#include <string>

#include "rheo/analysis.hpp"

namespace rheo::cli {

struct FitCommandOptions {
  FitOptions fit;
  std::optional<std::string> campaign;  ///< restrict to one campaign's points
  std::string format = "table";
};

/// Prints the power-law fits of mu(I) and phi(I) per (P, N) state (and pooled) to stdout.
/// Throws StoreError / std::invalid_argument (bad range) with context.
int cmd_fit(const std::filesystem::path& db, const FitCommandOptions& options);

/// Writes PREFIX.gp, PREFIX.dat and (with gnuplot on PATH) PREFIX.png; prints what it wrote.
int cmd_plot(const std::filesystem::path& db, const FitCommandOptions& options,
             const std::filesystem::path& out_prefix);

}  // namespace rheo::cli

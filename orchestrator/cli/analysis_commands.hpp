#pragma once
// `rheosweep fit`, `rheosweep plot` and `rheosweep report`: the analysis of a database's
// `points` and `runs` views (docs/analysis.md).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rheo/analysis.hpp"
#include "rheo/analysis_db.hpp"

namespace rheo::cli {

struct FitCommandOptions {
  AnalysisOptions analysis;
  std::optional<double> alpha_mu;       ///< print the fixed-alpha_mu variant with this exponent
  std::optional<std::string> campaign;  ///< restrict to one campaign
  std::string format = "table";
  bool store = true;  ///< write the analysis_* tables (`fits` view); needs a writable database
};

/// Fits every campaign (or one), prints the per-state and pooled power-law fits of mu(I) and
/// phi(I) and the agreement of the pooled states, and stores both alpha variants and the
/// fluctuation fits in the database. Throws StoreError / std::invalid_argument with context.
int cmd_fit(const std::filesystem::path& db, const FitCommandOptions& options);

/// Writes PREFIX.gp, PREFIX.dat and (with gnuplot on PATH) PREFIX.png; prints what it wrote.
int cmd_plot(const std::filesystem::path& db, const FitCommandOptions& options,
             const std::filesystem::path& out_prefix);

struct ReportCommandOptions {
  FitCommandOptions fit;
  std::vector<std::string> series_jobs;  ///< time series of these job ids (default: chosen)
};

/// Writes the static report folder OUT (index.html, figures, CSV tables); prints its path.
int cmd_report(const std::filesystem::path& db, const std::filesystem::path& out,
               const ReportCommandOptions& options);

}  // namespace rheo::cli

#pragma once
// `rheosweep report`: a static folder with index.html, the figures (gnuplot: SVG and PNG, and
// their .gp/.dat sources) and the tables as CSV, built from a database opened read-only
// (docs/analysis.md). Every number on the page comes from the database; fits are recomputed.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rheo/analysis_db.hpp"

namespace rheo {

struct ReportOptions {
  std::filesystem::path db;
  std::filesystem::path out;            ///< folder, created (files in it are overwritten)
  std::optional<std::string> campaign;  ///< needed when the database has several campaigns
  AnalysisOptions analysis;
  std::vector<std::string> series_jobs;  ///< time-series figures; empty: up to max_series chosen
  int max_series = 4;
};

struct ReportSummary {
  std::string campaign;
  std::filesystem::path index;  ///< OUT/index.html
  int figures = 0;              ///< figures written (each as .svg and .png when gnuplot ran)
  int tables = 0;               ///< CSV tables written
  std::int64_t open_jobs = 0;   ///< pending or running jobs of the campaign
  bool gnuplot = false;         ///< gnuplot was found and rendered the figures
  std::vector<std::string> failed_figures;  ///< figures gnuplot failed on (see warnings)
  std::vector<std::string> warnings;
};

/// Writes the report. Throws StoreError (database), std::invalid_argument (no or ambiguous
/// campaign, unknown --series job, bad options), std::runtime_error (I/O); a figure gnuplot
/// fails on is listed in failed_figures (and warnings), the rest of the report is written.
ReportSummary write_report(const ReportOptions& options);

}  // namespace rheo

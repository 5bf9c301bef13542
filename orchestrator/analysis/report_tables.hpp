#pragma once
// Internal to the report: its tables, each written as NAME.csv and (most) shown on the page.
#include <string>
#include <vector>

#include "report_data.hpp"

namespace rheo::analysis_detail {

struct Table {
  std::string name;                            ///< file stem: NAME.csv
  std::string title;                           ///< shown text
  std::string caption;                         ///< HTML
  std::vector<std::string> columns;            ///< the CSV header
  std::vector<std::vector<std::string>> rows;  ///< raw CSV values
  std::vector<std::string> html_columns;       ///< the page's header; empty: columns
  std::vector<std::vector<std::string>> html;  ///< the page's cells (HTML); empty: rows, escaped
  bool show_html = true;                       ///< false: only the CSV file is linked
};

/// T as CSV: its columns, then its rows.
std::string table_csv(const Table& t);

/// V with its error E for the page ("0.1 &plusmn; 0.002"; E left out unless finite and > 0);
/// "&ndash;" when V is not finite.
std::string plus_minus(double v, double e);

/// The report's tables, in page order: fits, fit_agreement, fluctuation_exponents, jamming,
/// zhat_fits, points, targets (only when the campaign has placements) and jobs.
std::vector<Table> report_tables(const ReportData& data, const AnalysisOptions& options);

}  // namespace rheo::analysis_detail

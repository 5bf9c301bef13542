#pragma once
// Internal to the analysis sources: the text of numbers and CSV lines in the files the
// analysis writes (`fit --format`, the report's tables and figure data, `plot`'s data).
#include <string>
#include <vector>

namespace rheo::analysis_detail {

/// V as printf's %.DIGITSg writes it ("nan", "inf" and "-inf" included).
std::string format_g(double v, int digits);

/// V as %.DIGITSg, or "" when V is not finite: a table cell without a value.
std::string finite_g(double v, int digits = 12);

/// CELLS as one CSV line (RFC 4180 quoting where a cell needs it), ending in "\n".
std::string csv_line(const std::vector<std::string>& cells);

}  // namespace rheo::analysis_detail

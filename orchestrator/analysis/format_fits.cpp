// format_fits: table, csv and json renderings of fit_rheology's rows; their fit columns are
// fit_columns.hpp's.
#include <algorithm>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cell_text.hpp"
#include "fit_columns.hpp"
#include "rheo/analysis.hpp"

namespace rheo {
namespace {

using analysis_detail::fit_column_name;
using analysis_detail::fit_message;
using analysis_detail::fit_number;
using analysis_detail::FitColumn;
using analysis_detail::FitField;
using analysis_detail::FitQuantity;
using analysis_detail::format_g;
using analysis_detail::is_fit_flag;
using analysis_detail::kFitColumns;
using analysis_detail::kFitQuantities;

std::string pooled_label(const StateFit& row) {
  return "P<=" + format_g(row.P, 6);
}

// ---- table ----

std::string with_error(double value, double error, bool fixed) {
  if (fixed) return format_g(value, 6) + " (fixed)";
  return format_g(value, 6) + " +- " + format_g(error, 2);
}

std::string format_table(const std::vector<StateFit>& fits) {
  std::vector<std::string> header{"P", "N", "n_points"};
  for (const FitQuantity& q : kFitQuantities)
    for (const FitColumn& column : kFitColumns)
      if (column.summary) header.push_back(fit_column_name(column, q.name));
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> notes;
  for (const StateFit& row : fits) {
    std::vector<std::string> line;
    line.push_back(row.pooled ? pooled_label(row) : format_g(row.P, 6));
    line.push_back(row.pooled ? "pooled" : std::to_string(row.N));
    line.push_back(std::to_string(row.n_points));
    for (const FitQuantity& q : kFitQuantities) {
      const PowerLawFit& fit = row.*q.fit;
      for (const FitColumn& column : kFitColumns) {
        if (!column.summary) continue;
        const double value = fit_number(fit, column.field);
        if (!fit.ok)
          line.emplace_back("-");
        else if (column.error == column.field)
          line.push_back(format_g(value, 5));
        else
          line.push_back(with_error(value, fit_number(fit, column.error),
                                    column.field == FitField::alpha && fit.alpha_fixed));
      }
    }
    const std::string message = fit_message(row);
    if (!message.empty())
      notes.push_back((row.pooled ? pooled_label(row) + " pooled"
                                  : "P=" + format_g(row.P, 6) + " N=" + std::to_string(row.N)) +
                      ": " + message);
    cells.push_back(std::move(line));
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t k = 0; k < header.size(); ++k) width[k] = header[k].size();
  for (const auto& line : cells)
    for (std::size_t k = 0; k < line.size(); ++k) width[k] = std::max(width[k], line[k].size());
  std::ostringstream out;
  auto emit = [&](const std::vector<std::string>& line) {
    for (std::size_t k = 0; k < line.size(); ++k) {
      out << line[k];
      if (k + 1 < line.size()) out << std::string(width[k] - line[k].size() + 2, ' ');
    }
    out << '\n';
  };
  emit(header);
  for (const auto& line : cells) emit(line);
  for (const auto& note : notes) out << "note: " << note << '\n';
  return out.str();
}

// ---- csv ----

std::string format_csv(const std::vector<StateFit>& fits) {
  std::vector<std::string> header{"P", "N", "pooled", "n_points"};
  for (const FitQuantity& q : kFitQuantities)
    for (const FitColumn& column : kFitColumns) header.push_back(fit_column_name(column, q.name));
  header.emplace_back("message");
  std::string out = analysis_detail::csv_line(header);
  for (const StateFit& row : fits) {
    std::vector<std::string> line{format_g(row.P, 12), row.pooled ? "" : std::to_string(row.N),
                                  row.pooled ? "1" : "0", std::to_string(row.n_points)};
    for (const FitQuantity& q : kFitQuantities) {
      const PowerLawFit& fit = row.*q.fit;
      for (const FitColumn& column : kFitColumns) {
        if (is_fit_flag(column.field))
          line.emplace_back(analysis_detail::fit_flag(fit, column.field) ? "1" : "0");
        else if (!fit.ok)
          line.emplace_back();
        else if (column.field == FitField::alpha_err && fit.alpha_fixed)
          line.emplace_back("0");  // a fixed exponent: no error
        else
          line.push_back(format_g(fit_number(fit, column.field), 12));
      }
    }
    line.push_back(fit_message(row));
    out += analysis_detail::csv_line(line);
  }
  return out;
}

// ---- json ----

std::string format_json(const std::vector<StateFit>& fits) {
  nlohmann::json rows = nlohmann::json::array();
  for (const StateFit& row : fits) {
    nlohmann::json j;
    j["P"] = row.pooled ? nlohmann::json(nullptr) : nlohmann::json(row.P);
    j["N"] = row.pooled ? nlohmann::json(nullptr) : nlohmann::json(row.N);
    j["pooled"] = row.pooled;
    if (row.pooled) {
      j["P_max"] = row.P;
      nlohmann::json members = nlohmann::json::array();
      for (const auto& [P, N] : row.members) members.push_back({{"P", P}, {"N", N}});
      j["members"] = members;
    }
    j["n_points"] = row.n_points;
    j["n_excluded"] = row.n_excluded;
    j["I_min"] = row.I_min;
    j["I_max"] = row.I_max;
    for (const FitQuantity& q : kFitQuantities) {
      const PowerLawFit& fit = row.*q.fit;
      for (const FitColumn& column : kFitColumns) {
        const std::string key = fit_column_name(column, q.name);
        if (is_fit_flag(column.field))
          j[key] = analysis_detail::fit_flag(fit, column.field);
        else
          j[key] = fit.ok ? nlohmann::json(fit_number(fit, column.field)) : nlohmann::json(nullptr);
      }
    }
    j["message"] = fit_message(row);
    rows.push_back(std::move(j));
  }
  return rows.dump(2) + "\n";
}

}  // namespace

std::string format_fits(const std::vector<StateFit>& fits, Format format) {
  switch (format) {
    case Format::table:
      return format_table(fits);
    case Format::csv:
      return format_csv(fits);
    case Format::json:
      return format_json(fits);
  }
  throw std::invalid_argument("format_fits: unknown format");
}

Format parse_format(const std::string& name) {
  if (name == "table") return Format::table;
  if (name == "csv") return Format::csv;
  if (name == "json") return Format::json;
  throw std::invalid_argument("format: must be one of table, csv, json, found \"" + name + "\"");
}

}  // namespace rheo

// format_fits: table, csv and json renderings of fit_rheology's rows.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rheo/analysis.hpp"
#include "rheo/util/encode.hpp"

namespace rheo {
namespace {

std::string number(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string state_message(const StateFit& row) {
  std::string message;
  auto add = [&](const char* what, const PowerLawFit& fit) {
    if (fit.message.empty()) return;
    if (!message.empty()) message += "; ";
    message += std::string(what) + ": " + fit.message;
  };
  add("mu", row.mu);
  add("phi", row.phi);
  return message;
}

std::string pooled_label(const StateFit& row) {
  return "P<=" + number(row.P, 6);
}

// ---- table ----

std::string with_error(double value, double error, bool fixed) {
  if (fixed) return number(value, 6) + " (fixed)";
  return number(value, 6) + " +- " + number(error, 2);
}

std::string format_table(const std::vector<StateFit>& fits) {
  const std::vector<std::string> header{"P",     "N",         "n_points", "mu_c",
                                        "A_mu",  "alpha_mu",  "R2_mu",    "phi_c",
                                        "A_phi", "alpha_phi", "R2_phi"};
  std::vector<std::vector<std::string>> cells;
  std::vector<std::string> notes;
  for (const StateFit& row : fits) {
    std::vector<std::string> line;
    line.push_back(row.pooled ? pooled_label(row) : number(row.P, 6));
    line.push_back(row.pooled ? "pooled" : std::to_string(row.N));
    line.push_back(std::to_string(row.n_points));
    for (const PowerLawFit* fit : {&row.mu, &row.phi}) {
      if (fit->ok) {
        line.push_back(with_error(fit->c, fit->c_err, false));
        line.push_back(with_error(fit->A, fit->A_err, false));
        line.push_back(with_error(fit->alpha, fit->alpha_err, fit->alpha_fixed));
        line.push_back(number(fit->r2, 5));
      } else {
        for (int k = 0; k < 4; ++k) line.emplace_back("-");
      }
    }
    const std::string message = state_message(row);
    if (!message.empty())
      notes.push_back((row.pooled ? pooled_label(row) + " pooled"
                                  : "P=" + number(row.P, 6) + " N=" + std::to_string(row.N)) +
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

const char* const kColumns[] = {"P",
                                "N",
                                "pooled",
                                "n_points",
                                "mu_c",
                                "mu_c_err",
                                "A_mu",
                                "A_mu_err",
                                "alpha_mu",
                                "alpha_mu_err",
                                "alpha_mu_fixed",
                                "R2_mu",
                                "chi2_mu",
                                "ok_mu",
                                "phi_c",
                                "phi_c_err",
                                "A_phi",
                                "A_phi_err",
                                "alpha_phi",
                                "alpha_phi_err",
                                "alpha_phi_fixed",
                                "R2_phi",
                                "chi2_phi",
                                "ok_phi",
                                "message"};

std::string format_csv(const std::vector<StateFit>& fits) {
  std::ostringstream out;
  for (std::size_t k = 0; k < std::size(kColumns); ++k) out << (k ? "," : "") << kColumns[k];
  out << '\n';
  for (const StateFit& row : fits) {
    out << number(row.P, 12) << ',' << (row.pooled ? "" : std::to_string(row.N)) << ','
        << (row.pooled ? 1 : 0) << ',' << row.n_points;
    for (const PowerLawFit* fit : {&row.mu, &row.phi}) {
      auto value = [&](double v) { return fit->ok ? number(v, 12) : std::string(); };
      out << ',' << value(fit->c) << ',' << value(fit->c_err) << ',' << value(fit->A) << ','
          << value(fit->A_err) << ',' << value(fit->alpha) << ','
          << (fit->alpha_fixed ? std::string(fit->ok ? "0" : "") : value(fit->alpha_err)) << ','
          << (fit->alpha_fixed ? 1 : 0) << ',' << value(fit->r2) << ',' << value(fit->chi2_per_dof)
          << ',' << (fit->ok ? 1 : 0);
    }
    out << ',' << util::csv_field(state_message(row)) << '\n';
  }
  return out.str();
}

// ---- json ----

nlohmann::json json_number(const PowerLawFit& fit, double v) {
  return fit.ok ? nlohmann::json(v) : nlohmann::json(nullptr);
}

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
    auto put = [&](const PowerLawFit& fit, const std::string& c_name, const std::string& suffix) {
      j[c_name] = json_number(fit, fit.c);
      j[c_name + "_err"] = json_number(fit, fit.c_err);
      j["A_" + suffix] = json_number(fit, fit.A);
      j["A_" + suffix + "_err"] = json_number(fit, fit.A_err);
      j["alpha_" + suffix] = json_number(fit, fit.alpha);
      j["alpha_" + suffix + "_err"] = json_number(fit, fit.alpha_err);
      j["alpha_" + suffix + "_fixed"] = fit.alpha_fixed;
      j["R2_" + suffix] = json_number(fit, fit.r2);
      j["chi2_" + suffix] = json_number(fit, fit.chi2_per_dof);
      j["ok_" + suffix] = fit.ok;
    };
    put(row.mu, "mu_c", "mu");
    put(row.phi, "phi_c", "phi");
    j["message"] = state_message(row);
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

#include "analysis_commands.hpp"

#include <iostream>
#include <stdexcept>

#include "rheo/store.hpp"

namespace rheo::cli {
namespace {

std::string sql_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

double number_or_nan(const nlohmann::json& cell) {
  return cell.is_number() ? cell.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

std::vector<RheologyPoint> read_points(const std::filesystem::path& db,
                                       const std::optional<std::string>& campaign) {
  if (!std::filesystem::exists(db)) throw StoreError(db.string() + ": no such database");
  auto store = Store::open(db, Store::Mode::read_only);
  std::string sql = "SELECT P, N, mu_ext, I, I_err, mu, mu_err, phi, phi_err, usable FROM points";
  if (campaign) sql += " WHERE campaign = " + sql_quote(*campaign);
  const auto result = store->query(sql);
  std::vector<RheologyPoint> points;
  for (const auto& row : result.rows) {
    RheologyPoint p{};
    p.P = number_or_nan(row[0]);
    p.N = row[1].is_number() ? row[1].get<long long>() : 0;
    p.mu_ext = number_or_nan(row[2]);
    p.I = number_or_nan(row[3]);
    p.I_err = number_or_nan(row[4]);
    p.mu = number_or_nan(row[5]);
    p.mu_err = number_or_nan(row[6]);
    p.phi = number_or_nan(row[7]);
    p.phi_err = number_or_nan(row[8]);
    p.usable = row[9].is_number() && row[9].get<double>() != 0;
    points.push_back(p);
  }
  if (points.empty()) {
    throw std::runtime_error(db.string() + ": the points view is empty" +
                             (campaign ? " for campaign \"" + *campaign + "\"" : std::string()) +
                             " (nothing has run yet?)");
  }
  return points;
}

}  // namespace

int cmd_fit(const std::filesystem::path& db, const FitCommandOptions& options) {
  const auto points = read_points(db, options.campaign);
  const auto fits = fit_rheology(points, options.fit);
  std::cout << format_fits(fits, parse_format(options.format));
  return 0;
}

int cmd_plot(const std::filesystem::path& db, const FitCommandOptions& options,
             const std::filesystem::path& out_prefix) {
  const auto points = read_points(db, options.campaign);
  const auto fits = fit_rheology(points, options.fit);
  const auto files = write_rheology_plot(points, fits, out_prefix);
  std::cout << "wrote " << files.script.string() << " and " << files.data.string() << '\n';
  if (files.png) {
    std::cout << "wrote " << files.png->string() << '\n';
  } else if (!files.message.empty()) {
    std::cout << files.message << '\n';
  }
  return 0;
}

}  // namespace rheo::cli

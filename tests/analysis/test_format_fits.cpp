#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "rheo/analysis.hpp"
#include "synthetic.hpp"

namespace rheo {
namespace {

std::vector<RheologyPoint> points_for(double P, long long N, int n, double mu_c) {
  std::vector<RheologyPoint> out;
  for (double I : test::log_spaced(7e-3, 5e-2, n)) {
    RheologyPoint p;
    p.P = P;
    p.N = N;
    p.I = I;
    p.mu = mu_c + 0.6 * std::pow(I, 0.4);
    p.mu_err = 1e-3;
    p.phi = 0.639 - 0.3 * std::pow(I, 0.5);
    p.phi_err = 1e-3;
    out.push_back(p);
  }
  return out;
}

// States (1e-5, 1000) and (1e-4, 1000) fit; (1e-4, 300) has too few points; plus the pooled row.
std::vector<StateFit> sample_fits() {
  auto points = points_for(1e-5, 1000, 8, 0.1);
  for (auto extra : {points_for(1e-4, 1000, 8, 0.12), points_for(1e-4, 300, 2, 0.08)})
    points.insert(points.end(), extra.begin(), extra.end());
  return fit_rheology(points);
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(FormatFits, TableHasTheColumnsAndNotes) {
  const auto fits = sample_fits();
  ASSERT_EQ(fits.size(), 4u);
  const std::string table = format_fits(fits, Format::table);
  const auto rows = lines(table);
  ASSERT_GE(rows.size(), 5u);
  for (const char* column : {"P", "N", "n_points", "mu_c", "A_mu", "alpha_mu", "R2_mu", "phi_c",
                             "A_phi", "alpha_phi", "R2_phi"})
    EXPECT_NE(rows[0].find(column), std::string::npos) << column;
  EXPECT_NE(rows[1].find("1e-05"), std::string::npos) << rows[1];
  EXPECT_NE(rows[1].find("0.1 +- "), std::string::npos) << rows[1];
  EXPECT_NE(rows[2].find("300"), std::string::npos) << rows[2];
  EXPECT_NE(rows[2].find(" - "), std::string::npos) << rows[2];
  EXPECT_NE(rows[4].find("pooled"), std::string::npos) << rows[4];
  EXPECT_NE(table.find("note: P=0.0001 N=300: mu: power-law fit: too few points"),
            std::string::npos)
      << table;
}

TEST(FormatFits, TableShowsFixedExponent) {
  FitOptions options;
  options.fixed_alpha_mu = 0.35;
  const auto fits = fit_rheology(points_for(1e-5, 1000, 8, 0.1), options);
  EXPECT_NE(format_fits(fits, Format::table).find("0.35 (fixed)"), std::string::npos);
}

TEST(FormatFits, CsvHasTheHeaderAndOneLinePerRow) {
  const auto fits = sample_fits();
  const auto rows = lines(format_fits(fits, Format::csv));
  ASSERT_EQ(rows.size(), fits.size() + 1);
  EXPECT_EQ(rows[0],
            "P,N,pooled,n_points,mu_c,mu_c_err,A_mu,A_mu_err,alpha_mu,alpha_mu_err,alpha_mu_fixed,"
            "R2_mu,chi2_mu,ok_mu,phi_c,phi_c_err,A_phi,A_phi_err,alpha_phi,alpha_phi_err,"
            "alpha_phi_fixed,R2_phi,chi2_phi,ok_phi,message");
  EXPECT_EQ(rows[1].rfind("1e-05,1000,0,8,0.1", 0), 0u) << rows[1];
  // Not-ok fits have empty numeric fields.
  EXPECT_EQ(rows[2].rfind("0.0001,300,0,2,,,,,,,0,,,0,", 0), 0u) << rows[2];
  EXPECT_EQ(rows[4].rfind("0.0001,,1,", 0), 0u) << rows[4];
}

TEST(FormatFits, JsonIsAnArrayOfObjectsWithNullsForFailedFits) {
  const auto fits = sample_fits();
  const auto j = nlohmann::json::parse(format_fits(fits, Format::json));
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[0]["P"], 1e-5);
  EXPECT_EQ(j[0]["N"], 1000);
  EXPECT_NEAR(j[0]["mu_c"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(j[0]["alpha_phi"].get<double>(), 0.5, 1e-6);
  EXPECT_TRUE(j[0]["ok_mu"].get<bool>());
  EXPECT_TRUE(j[0]["R2_mu"].is_number());
  EXPECT_TRUE(j[1]["mu_c"].is_null());
  EXPECT_FALSE(j[1]["ok_phi"].get<bool>());
  EXPECT_NE(j[1]["message"].get<std::string>().find("too few points"), std::string::npos);
  EXPECT_TRUE(j[3]["pooled"].get<bool>());
  EXPECT_TRUE(j[3]["P"].is_null());
  EXPECT_EQ(j[3]["P_max"], 1e-4);
  EXPECT_EQ(j[3]["members"].size(), 3u);
}

TEST(FormatFits, ParseFormat) {
  EXPECT_EQ(parse_format("table"), Format::table);
  EXPECT_EQ(parse_format("csv"), Format::csv);
  EXPECT_EQ(parse_format("json"), Format::json);
  try {
    parse_format("xml");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"xml\""), std::string::npos);
  }
}

}  // namespace
}  // namespace rheo

// The one list of fit columns (fit_columns.hpp) and the writers that use it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "fit_columns.hpp"
#include "rheo/analysis.hpp"
#include "rheo/store.hpp"

namespace rheo::analysis_detail {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> all_fit_columns() {
  std::vector<std::string> names;
  for (const FitQuantity& q : kFitQuantities)
    for (const FitColumn& column : kFitColumns) names.push_back(fit_column_name(column, q.name));
  return names;
}

TEST(FitColumns, NamesAreTheFitsViewsColumnsInOrder) {
  const std::vector<std::string> expected{
      "mu_c",          "mu_c_err",        "A_mu",   "A_mu_err",  "alpha_mu",
      "alpha_mu_err",  "alpha_mu_fixed",  "R2_mu",  "chi2_mu",   "ok_mu",
      "phi_c",         "phi_c_err",       "A_phi",  "A_phi_err", "alpha_phi",
      "alpha_phi_err", "alpha_phi_fixed", "R2_phi", "chi2_phi",  "ok_phi"};
  EXPECT_EQ(all_fit_columns(), expected);
}

TEST(FitColumns, TheAnalysisFitsTableHasEveryColumnInOrder) {
  const fs::path db =
      fs::temp_directory_path() / ("rheo_fit_columns_" + std::to_string(::getpid()) + ".db");
  fs::remove(db);
  std::vector<std::string> table;
  Store::open(db, Store::Mode::read_write);  // creates the schema
  table =
      Store::open(db, Store::Mode::read_only)->query("SELECT * FROM analysis_fits LIMIT 0").columns;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
  const auto names = all_fit_columns();
  const auto first = std::find(table.begin(), table.end(), names.front());
  ASSERT_NE(first, table.end());
  ASSERT_GE(static_cast<std::size_t>(table.end() - first), names.size());
  EXPECT_EQ(std::vector<std::string>(first, first + static_cast<std::ptrdiff_t>(names.size())),
            names);
}

TEST(FitColumns, SummaryColumnsAreTheShortTablesWithTheirErrors) {
  std::vector<std::string> summary;
  for (const FitColumn& column : kFitColumns) {
    if (!column.summary) continue;
    summary.push_back(fit_column_name(column, "mu"));
    if (column.error != column.field) {
      EXPECT_FALSE(is_fit_flag(column.error));
      EXPECT_EQ(fit_column_name(column, "mu") + "_err",
                fit_column_name(
                    *std::find_if(std::begin(kFitColumns), std::end(kFitColumns),
                                  [&](const FitColumn& c) { return c.field == column.error; }),
                    "mu"));
    }
  }
  EXPECT_EQ(summary, (std::vector<std::string>{"mu_c", "A_mu", "alpha_mu", "R2_mu"}));
}

TEST(FitColumns, NumbersAndFlagsOfAFit) {
  PowerLawFit fit;
  fit.c = 1;
  fit.c_err = 2;
  fit.A = 3;
  fit.A_err = 4;
  fit.alpha = 5;
  fit.alpha_err = 6;
  fit.r2 = 7;
  fit.chi2_per_dof = 8;
  fit.alpha_fixed = true;
  fit.ok = false;
  std::vector<double> numbers;
  for (const FitColumn& column : kFitColumns) numbers.push_back(fit_number(fit, column.field));
  EXPECT_EQ(numbers, (std::vector<double>{1, 2, 3, 4, 5, 6, 1, 7, 8, 0}));
  EXPECT_TRUE(fit_flag(fit, FitField::alpha_fixed));
  EXPECT_FALSE(fit_flag(fit, FitField::ok));
  EXPECT_FALSE(fit_flag(fit, FitField::c));
}

TEST(FitColumns, MessageNamesEachQuantityWithOne) {
  StateFit f;
  EXPECT_EQ(fit_message(f), "");
  f.phi.message = "too few points";
  EXPECT_EQ(fit_message(f), "phi: too few points");
  f.mu.message = "unweighted";
  EXPECT_EQ(fit_message(f), "mu: unweighted; phi: too few points");
}

TEST(FitColumns, FitCsvHeaderIsTheStateThenTheColumnsThenTheMessage) {
  std::istringstream csv(format_fits({}, Format::csv));
  std::string header;
  std::getline(csv, header);
  std::string expected = "P,N,pooled,n_points";
  for (const auto& name : all_fit_columns()) expected += "," + name;
  EXPECT_EQ(header, expected + ",message");
}

}  // namespace
}  // namespace rheo::analysis_detail

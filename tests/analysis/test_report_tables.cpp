// The report's tables (report_tables.hpp): CSV, the page's cells, and the fits table's columns
// from the one fit-column list.
#include <gtest/gtest.h>

#include <cmath>

#include "fit_columns.hpp"
#include "report_tables.hpp"

namespace rheo::analysis_detail {
namespace {

const Table& find(const std::vector<Table>& tables, const std::string& name) {
  for (const Table& t : tables)
    if (t.name == name) return t;
  throw std::runtime_error("no table " + name);
}

ReportData data_with_one_fit() {
  ReportData d;
  d.campaign = "c";
  StateFit f;
  f.P = 1e-4;
  f.N = 1000;
  f.n_points = 5;
  f.mu.ok = true;
  f.mu.c = 0.1;
  f.mu.c_err = 0.002;
  f.mu.A = 0.6;
  f.mu.alpha = 0.35;
  f.mu.alpha_fixed = true;
  f.mu.r2 = 0.99;
  f.phi.message = "<b>too few</b> points";
  d.analysis.free_fits = {f};
  RunRow r;
  r.job_id = "j,1";
  r.status = "done";
  r.reason = "say \"why\"";
  d.runs = {r};
  return d;
}

TEST(ReportTables, CsvQuotesTheCellsThatNeedIt) {
  Table t;
  t.columns = {"a", "b"};
  t.rows = {{"1", "x,y"}, {"", "q\"q"}};
  EXPECT_EQ(table_csv(t), "a,b\n1,\"x,y\"\n,\"q\"\"q\"\n");
}

TEST(ReportTables, PlusMinusShowsAnErrorOnlyWhenThereIsOne) {
  EXPECT_EQ(plus_minus(0.123456, 0.00123), "0.1235 &plusmn; 0.0012");
  EXPECT_EQ(plus_minus(0.5, 0), "0.5");
  EXPECT_EQ(plus_minus(0.5, NAN), "0.5");
  EXPECT_EQ(plus_minus(NAN, 1), "&ndash;");
}

TEST(ReportTables, InPageOrderWithTargetsOnlyWhenThereAreAny) {
  ReportData d = data_with_one_fit();
  std::vector<std::string> names;
  for (const Table& t : report_tables(d, AnalysisOptions{})) names.push_back(t.name);
  EXPECT_EQ(names, (std::vector<std::string>{"fits", "fit_agreement", "fluctuation_exponents",
                                             "jamming", "zhat_fits", "points", "jobs"}));
  d.targets.emplace_back();
  EXPECT_EQ(report_tables(d, AnalysisOptions{}).size(), 8u);
}

TEST(ReportTables, FitsColumnsAreTheFitColumnsWithoutFlags) {
  const Table t = find(report_tables(data_with_one_fit(), AnalysisOptions{}), "fits");
  std::vector<std::string> expected{"variant", "P", "N", "pooled", "n_points"};
  std::vector<std::string> page{"variant", "P", "N", "points"};
  for (const FitQuantity& q : kFitQuantities)
    for (const FitColumn& c : kFitColumns) {
      if (is_fit_flag(c.field)) continue;
      expected.push_back(fit_column_name(c, q.name));
      if (c.summary) page.push_back(fit_column_name(c, q.name));
    }
  expected.emplace_back("message");
  page.emplace_back("message");
  EXPECT_EQ(t.columns, expected);
  EXPECT_EQ(t.html_columns, page);
  ASSERT_EQ(t.rows.size(), 1u);
  ASSERT_EQ(t.rows[0].size(), t.columns.size());
  ASSERT_EQ(t.html[0].size(), t.html_columns.size());
  std::map<std::string, std::string> row, cell;
  for (std::size_t k = 0; k < t.columns.size(); ++k) row[t.columns[k]] = t.rows[0][k];
  for (std::size_t k = 0; k < t.html_columns.size(); ++k) cell[t.html_columns[k]] = t.html[0][k];
  EXPECT_EQ(row["mu_c"], "0.1");
  EXPECT_EQ(row["alpha_mu"], "0.35");
  EXPECT_EQ(row["alpha_mu_err"], "");  // fixed: no error
  EXPECT_EQ(row["phi_c"], "");         // not ok
  EXPECT_EQ(row["message"], "phi: <b>too few</b> points");
  EXPECT_EQ(cell["mu_c"], "0.1 &plusmn; 0.002");
  EXPECT_EQ(cell["alpha_mu"], "0.35 (fixed)");
  EXPECT_EQ(cell["R2_mu"], "0.99");
  EXPECT_EQ(cell["phi_c"], "&ndash;");
  EXPECT_EQ(cell["message"], "phi: &lt;b&gt;too few&lt;/b&gt; points");
}

TEST(ReportTables, JobsAreOnlyInTheCsvWithTheirStringsRaw) {
  const Table t = find(report_tables(data_with_one_fit(), AnalysisOptions{}), "jobs");
  EXPECT_FALSE(t.show_html);
  EXPECT_TRUE(t.html.empty());
  EXPECT_NE(table_csv(t).find("\"j,1\""), std::string::npos) << table_csv(t);
  EXPECT_NE(table_csv(t).find("\"say \"\"why\"\"\""), std::string::npos) << table_csv(t);
}

}  // namespace
}  // namespace rheo::analysis_detail

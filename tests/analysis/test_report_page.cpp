// The report's index.html (report_page.hpp): escaping of database strings, images only for
// rendered figures, the tables' own header and cells.
#include <gtest/gtest.h>

#include "report_page.hpp"

namespace rheo::analysis_detail {
namespace {

bool has(const std::string& html, const std::string& part) {
  return html.find(part) != std::string::npos;
}

struct Page {
  ReportData data;
  ReportOptions options;
  ReportSummary summary;
  std::vector<Figure> figures;
  std::vector<Table> tables;
  std::string html() const { return report_page(data, options, summary, figures, tables); }
};

Page sample_page() {
  Page p;
  p.data.campaign = "<script>alert('x')</script>";
  RunRow r;
  r.status = "done<i>";
  p.data.runs = {r};
  p.data.status_counts = {{"done<i>", 1}};
  p.data.analysis_versions = {{"2&3", 1}};
  p.options.db = "/data/a<b>.db";
  p.summary.gnuplot = true;
  Figure drawn, failed;
  drawn.name = "mu_I";
  drawn.caption = "Points <b>and</b> lines.";
  failed.name = "Z_I";
  failed.width = 1200;
  p.figures = {drawn, failed};
  p.summary.failed_figures = {"Z_I"};
  Table raw, custom;
  raw.name = "jobs_like";
  raw.title = "Raw & cells";
  raw.columns = {"a<", "b"};
  raw.rows = {{"<x>", "y"}};
  custom.name = "custom";
  custom.title = "Custom";
  custom.columns = {"csv_a", "csv_b"};
  custom.html_columns = {"shown"};
  custom.rows = {{"1", "2"}};
  custom.html = {{"1 &plusmn; 2"}};
  p.tables = {raw, custom};
  return p;
}

TEST(ReportPage, DatabaseStringsAreEscaped) {
  const std::string html = sample_page().html();
  EXPECT_FALSE(has(html, "<script>")) << html;
  EXPECT_TRUE(has(html, "<title>rheosweep report: &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"))
      << html;
  EXPECT_TRUE(has(html, "1 done&lt;i&gt;")) << html;
  EXPECT_TRUE(has(html, "2&amp;3 (1 results)")) << html;
  EXPECT_TRUE(has(html, "/data/a&lt;b&gt;.db")) << html;
}

TEST(ReportPage, OnlyRenderedFiguresHaveImages) {
  const std::string html = sample_page().html();
  EXPECT_TRUE(has(html, "<img src=\"mu_I.svg\"")) << html;
  EXPECT_FALSE(has(html, "<img src=\"Z_I.svg\"")) << html;
  EXPECT_TRUE(has(html, "<figure id=\"fig-Z_I\" class=\"wide\">")) << html;
  EXPECT_TRUE(has(html, "<a href=\"Z_I.gp\">gnuplot</a>")) << html;
  EXPECT_TRUE(has(html, "Points <b>and</b> lines.")) << html;  // captions are HTML
  Page p = sample_page();
  p.summary.gnuplot = false;
  EXPECT_FALSE(has(p.html(), "<img ")) << p.html();
}

TEST(ReportPage, TablesShowTheirOwnHeaderAndCells) {
  const std::string html = sample_page().html();
  EXPECT_TRUE(has(html, "<h3 id=\"table-jobs_like\">Raw &amp; cells</h3>")) << html;
  EXPECT_TRUE(has(html, "<th>a&lt;</th><th>b</th>")) << html;
  EXPECT_TRUE(has(html, "<td>&lt;x&gt;</td>")) << html;
  EXPECT_TRUE(has(html, "<th>shown</th></tr>")) << html;
  EXPECT_FALSE(has(html, "<th>csv_a</th>")) << html;
  EXPECT_TRUE(has(html, "<td>1 &plusmn; 2</td>")) << html;
  EXPECT_TRUE(has(html, "<a href=\"custom.csv\">custom.csv</a> (1 rows)")) << html;
}

TEST(ReportPage, OpenJobsGetABanner) {
  Page p = sample_page();
  EXPECT_FALSE(has(p.html(), "id=\"open-jobs\""));
  p.summary.open_jobs = 1;
  EXPECT_TRUE(has(p.html(), "1 of 1 jobs are open")) << p.html();
}

}  // namespace
}  // namespace rheo::analysis_detail

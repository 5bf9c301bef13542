// report_page: the report's index.html.
#include "report_page.hpp"

#include <algorithm>
#include <sstream>

#include "cell_text.hpp"
#include "rheo/util/encode.hpp"
#include "rheo/util/utc_time.hpp"
#include "rheo/version.hpp"

namespace rheo::analysis_detail {

std::string report_page(const ReportData& data, const ReportOptions& options,
                        const ReportSummary& summary, const std::vector<Figure>& figures,
                        const std::vector<Table>& tables) {
  namespace fs = std::filesystem;
  const std::string& campaign = data.campaign;
  const std::string icol = i_column(options.analysis.convention);
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<title>rheosweep report: " << util::html_escape(campaign) << "</title>\n"
    << "<style>\nbody{font-family:sans-serif;margin:1.5em auto;max-width:1260px;color:#222}"
       "\ntable{border-collapse:collapse;font-size:0.85em;margin:0.5em 0}"
       "\ntd,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
       "\nth{background:#f0f0f0}\nfigure{display:inline-block;margin:0.4em;vertical-align:top;"
       "width:600px}\nfigure.wide{width:1200px}\nfigure img{width:100%;height:auto;border:1px "
       "solid #ddd}\nfigcaption{font-size:0.85em}\n.banner{background:#fff3cd;border:1px solid "
       "#e0c060;padding:0.6em}"
       "\n.meta td{text-align:left}\n</style>\n</head>\n<body>\n";
  h << "<h1>rheosweep report: campaign &ldquo;" << util::html_escape(campaign) << "&rdquo;</h1>\n";
  if (summary.open_jobs > 0)
    h << "<p class=\"banner\" id=\"open-jobs\">The campaign is still running: " << summary.open_jobs
      << " of " << data.runs.size()
      << " jobs are open (pending or running). Figures and tables show the results so "
         "far.</p>\n";
  std::string version_text;
  for (const auto& [v, n] : data.analysis_versions)
    version_text += (version_text.empty() ? "" : ", ") + util::html_escape(v) + " (" +
                    std::to_string(n) + " results)";
  if (version_text.empty()) version_text = "1 (no results yet)";
  std::string count_text;
  for (const auto& [s, n] : data.status_counts)
    count_text += (count_text.empty() ? "" : ", ") + std::to_string(n) + " " + util::html_escape(s);
  h << "<table class=\"meta\">\n"
    << "<tr><th>database</th><td>" << util::html_escape(fs::absolute(options.db).string())
    << "</td></tr>\n"
    << "<tr><th>generated</th><td>" << util::utc_now_ms() << " by rheosweep " << rheosweep_version()
    << "</td></tr>\n"
    << "<tr><th>analysis version</th><td id=\"analysis-version\">" << version_text << "</td></tr>\n"
    << "<tr><th>jobs</th><td>" << data.runs.size() << " jobs: " << count_text
    << " (<a href=\"jobs.csv\">jobs.csv</a> lists every job id)</td></tr>\n"
    << "<tr><th>inertial number</th><td>I = " << util::html_escape(icol)
    << (options.analysis.convention == IConvention::paper
            ? " (the paper's I = gdot_paper (d/2) sqrt(rho/P) = I_standard / 4)"
            : " (standard I = gdot d sqrt(rho/P), gdot the engineering shear rate; the paper's "
              "is I/4)")
    << "; fit window " << finite_g(options.analysis.fit.I_min) << " &lt; I &lt; "
    << finite_g(options.analysis.fit.I_max) << "</td></tr>\n"
    << "<tr><th>fits</th><td>recomputed from the database for this page (GSL "
       "multifit_nlinear); <code>rheosweep fit</code> stores the same fits in the "
       "<code>fits</code> view</td></tr>\n"
    << "</table>\n";
  h << "<h2>Contents</h2>\n<ul>\n";
  for (const Figure& f : figures)
    h << "<li><a href=\"#fig-" << f.name << "\">" << util::html_escape(f.name) << "</a></li>\n";
  for (const Table& t : tables)
    h << "<li><a href=\"#table-" << t.name << "\">" << util::html_escape(t.title) << "</a></li>\n";
  h << "</ul>\n<h2>Figures</h2>\n";
  for (const Figure& f : figures) {
    h << "<figure id=\"fig-" << f.name << "\"" << (f.width > 1000 ? " class=\"wide\"" : "")
      << ">\n";
    const bool rendered =
        summary.gnuplot && std::find(summary.failed_figures.begin(), summary.failed_figures.end(),
                                     f.name) == summary.failed_figures.end();
    if (rendered)
      h << "<img src=\"" << f.name << ".svg\" width=\"" << f.width << "\" height=\"" << f.height
        << "\" alt=\"" << util::html_escape(f.name) << "\">\n";
    h << "<figcaption><b>" << util::html_escape(f.name) << ".</b> " << f.caption << " [";
    if (rendered)
      h << "<a href=\"" << f.name << ".svg\">SVG</a> <a href=\"" << f.name << ".png\">PNG</a> ";
    h << "<a href=\"" << f.name << ".gp\">gnuplot</a> <a href=\"" << f.name
      << ".dat\">data</a>]</figcaption>\n</figure>\n";
  }
  h << "<h2>Tables</h2>\n";
  for (const Table& t : tables) {
    h << "<h3 id=\"table-" << t.name << "\">" << util::html_escape(t.title) << "</h3>\n<p>"
      << t.caption << " <a href=\"" << t.name << ".csv\">" << t.name << ".csv</a> ("
      << t.rows.size() << " rows)</p>\n";
    if (!t.show_html) continue;
    const bool custom = !t.html.empty();
    const std::vector<std::string>& head = t.html_columns.empty() ? t.columns : t.html_columns;
    h << "<table class=\"data\" id=\"data-" << t.name << "\">\n<tr>";
    for (const auto& c : head) h << "<th>" << util::html_escape(c) << "</th>";
    h << "</tr>\n";
    const auto& body = custom ? t.html : t.rows;
    for (const auto& r : body) {
      h << "<tr>";
      for (const auto& c : r) h << "<td>" << (custom ? c : util::html_escape(c)) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

}  // namespace rheo::analysis_detail

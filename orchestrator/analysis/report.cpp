// write_report: the static report folder (index.html, gnuplot figures as SVG and PNG, CSV
// tables) of one campaign, from a database opened read-only. The parts: report_data (what it
// reads), report_folder (where it writes), report_figures and report_figure (the figures and
// their gnuplot), report_tables (the tables) and report_page (index.html).
#include "rheo/report.hpp"

#include "report_data.hpp"
#include "report_figures.hpp"
#include "report_folder.hpp"
#include "report_page.hpp"
#include "report_tables.hpp"

namespace rheo {

ReportSummary write_report(const ReportOptions& o) {
  using namespace analysis_detail;
  if (!std::filesystem::exists(o.db)) throw StoreError(o.db.string() + ": no such database");
  auto store = Store::open(o.db, Store::Mode::read_only);
  ReportData data = read_report_data(*store, o);
  ReportSummary summary;
  summary.campaign = data.campaign;
  summary.open_jobs = data.open_jobs;

  FigureStyles st;
  for (const auto& p : data.analysis.points) st.add(p.fit.P, p.fit.N);
  for (const auto& r : data.runs) st.add(r.P, r.N);
  st.sort();

  prepare_report_folder(o.out, o.db);
  data.series = read_series(*store, data, o, summary.warnings);
  data.targets = read_targets(*store, data.campaign);

  const std::string I_label = o.analysis.convention == IConvention::paper ? "I_{paper}" : "I";
  std::vector<Figure> figures = analysis_figures(data.analysis, st, I_label);
  for (const JobSeries& s : data.series) figures.push_back(series_figure(s, st, I_label));
  for (Figure& f : status_figures(data.runs, st)) figures.push_back(std::move(f));
  for (Figure& f : arrest_boundary_figures(data.targets)) figures.push_back(std::move(f));
  render_figures(figures, o.out, o.db, summary);
  if (const std::string w = unplotted_points_warning(data.analysis); !w.empty())
    summary.warnings.push_back(w);

  const std::vector<Table> tables = report_tables(data, o.analysis);
  for (const Table& t : tables) write_report_file(o.out / (t.name + ".csv"), table_csv(t), o.db);
  summary.tables = static_cast<int>(tables.size());

  summary.index = o.out / "index.html";
  // Last, in one rename: until then the folder's index.html says the report is incomplete.
  write_report_file(summary.index, report_page(data, o, summary, figures, tables), o.db);
  return summary;
}

}  // namespace rheo

#pragma once
// Internal to the report: its page, index.html, linking every figure and table.
#include <string>
#include <vector>

#include "report_data.hpp"
#include "report_figure.hpp"
#include "report_tables.hpp"

namespace rheo::analysis_detail {

/// index.html of the report: the campaign's facts (database, time, analysis versions, job
/// counts, I convention and fit window of OPTIONS), a banner while jobs are open, the figures
/// (an image for each that SUMMARY says was rendered) and the tables (those with show_html
/// in full). Every string from the database is HTML-escaped; captions and Table::html cells
/// are HTML already.
std::string report_page(const ReportData& data, const ReportOptions& options,
                        const ReportSummary& summary, const std::vector<Figure>& figures,
                        const std::vector<Table>& tables);

}  // namespace rheo::analysis_detail

#pragma once
// Internal to the report: its figures, built from the data it read (report_data.hpp).
#include <string>
#include <vector>

#include "report_data.hpp"
#include "report_figure.hpp"

namespace rheo::analysis_detail {

/// The figures of the campaign's analysis, in page order: mu(I), phi(I) and their shifted
/// forms, N1/P, N0/P and Z against I (Z with the jamming references), Z - Z_J, the
/// fluctuation scaling of each paper property and the fit parameters against N. I_LABEL: the
/// I axis' label (I or I_{paper}).
std::vector<Figure> analysis_figures(const CampaignAnalysis& a, const FigureStyles& st,
                                     const std::string& I_label);

/// The time series of one job: I, mu, phi and Z against t (at most about 4000 samples drawn).
Figure series_figure(const JobSeries& series, const FigureStyles& st, const std::string& I_label);

/// One status map per pressure of ST: every shear run at (N, mu_ext), coloured by status.
std::vector<Figure> status_figures(const std::vector<RunRow>& runs, const FigureStyles& st);

/// mu_c,arrest against N from the reached arrest boundaries of TARGETS, beside Peyneau and
/// Roux's fit; none when no boundary is reached.
std::vector<Figure> arrest_boundary_figures(const std::vector<PlacementRecord>& targets);

/// The warning that points with I <= 0 are missing from the logarithmic I axes; empty when
/// there are none.
std::string unplotted_points_warning(const CampaignAnalysis& a);

}  // namespace rheo::analysis_detail

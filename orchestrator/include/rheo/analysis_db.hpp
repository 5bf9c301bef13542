#pragma once
// The analysis of one campaign read from a database: the points in a chosen inertial-number
// convention, the per-state and pooled fits (alpha_mu free and fixed), the agreement of the
// pooled states' parameters, the fluctuation scaling and the jamming reference with its
// Z - Z_J fits; and their storage in the analysis_* tables behind the `fits`, `fit_agreement`,
// `fluctuation_fits` and `zhat_fits` views (docs/analysis.md).
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rheo/analysis.hpp"
#include "rheo/store.hpp"

namespace rheo {

struct AnalysisOptions {
  FitOptions fit;                               ///< I window in the chosen convention
  IConvention convention = IConvention::paper;  ///< which I the fits and windows use
  double fixed_alpha_mu = 0.35;                 ///< the 'fixed' variant (DeGiuli et al.)
  FluctuationOptions fluctuations;
};

/// One row of `points` with what the report draws (I in the analysis convention).
struct PointRow {
  RheologyPoint fit;  ///< P, N, mu_ext, I, I_err, mu, mu_err, phi, phi_err, usable
  double I_standard = 0, I_paper = 0;
  double Z = 0, Z_err = 0, N1_P = 0, N1_P_err = 0, N0_P = 0, N0_P_err = 0;
  int n_realizations = 0, n_done = 0, n_arrested = 0, n_not_simple_shear = 0, n_failed = 0;
};

struct ParameterAgreement {
  std::string variant;    ///< "free" or "fixed"
  std::string parameter;  ///< mu_c, A_mu, alpha_mu, phi_c, A_phi, alpha_phi
  double P_max = 0;
  AgreementTest test;
};

struct CampaignAnalysis {
  std::string campaign;
  AnalysisOptions options;
  std::vector<PointRow> points;
  std::vector<StateFit> free_fits;   ///< alpha_mu free (rows of fit_rheology)
  std::vector<StateFit> fixed_fits;  ///< alpha_mu = options.fixed_alpha_mu
  std::vector<ParameterAgreement> agreement;
  std::map<std::string, std::vector<FluctuationPoint>> fluctuation_points;  ///< by property
  std::vector<FluctuationFit> fluctuation_fits;
  std::vector<JammingReference> jamming;  ///< the `jamming` view's rows of the campaign
  std::vector<ZhatFit> zhat_fits;         ///< Z - Z_J vs P^-1/2 I per state
};

/// The inertial number of CONVENTION from a row that has both (I standard, I_PAPER the
/// paper's); NaN when it has no number.
inline double in_convention(IConvention convention, const std::optional<double>& I,
                            const std::optional<double>& I_paper) {
  return (convention == IConvention::paper ? I_paper : I)
      .value_or(std::numeric_limits<double>::quiet_NaN());
}

/// Reads CAMPAIGN's points and variances from a read-only STORE and fits them. Throws
/// std::invalid_argument for bad options, StoreError on database errors.
CampaignAnalysis analyse_campaign(const Store& store, const std::string& campaign,
                                  const AnalysisOptions& options);

/// Replaces ANALYSIS.campaign's rows of the analysis_* tables (STORE read-write).
/// FITTED_AT: ISO-8601 UTC time stamp stored with every row.
void store_analysis(Store& store, const CampaignAnalysis& analysis, const std::string& fitted_at);

}  // namespace rheo

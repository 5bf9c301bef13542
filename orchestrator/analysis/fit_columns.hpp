#pragma once
// Internal to the analysis sources: the columns of a state's power-law fits, listed once for
// every writer of fit rows: the analysis_fits table (store_analysis), `fit --format table|csv|
// json` (format_fits) and the report's fits table (its CSV and its HTML).
#include <string>
#include <string_view>

#include "rheo/analysis.hpp"

namespace rheo::analysis_detail {

/// A fitted quantity of a StateFit, named as in its columns (mu_c, A_phi, ...).
struct FitQuantity {
  const char* name;  ///< "mu", "phi"
  PowerLawFit StateFit::*fit;
};

/// mu(I), then phi(I): the order of the quantities' columns.
inline constexpr FitQuantity kFitQuantities[] = {{"mu", &StateFit::mu}, {"phi", &StateFit::phi}};

/// What a column holds of a PowerLawFit.
enum class FitField { c, c_err, A, A_err, alpha, alpha_err, alpha_fixed, r2, chi2, ok };

/// One column of a quantity's fit, named PREFIX + quantity + SUFFIX (mu_c_err, A_phi, ok_mu).
struct FitColumn {
  FitField field;
  const char* prefix;
  const char* suffix;
  FitField error;  ///< the column holding this one's 1-sigma error; FIELD itself when none
  bool summary;    ///< shown in the short tables (`fit --format table`, the report's page)
};

/// Every column of one quantity, in the order of the fits view and `fit --format csv`.
inline constexpr FitColumn kFitColumns[] = {
    {FitField::c, "", "_c", FitField::c_err, true},
    {FitField::c_err, "", "_c_err", FitField::c_err, false},
    {FitField::A, "A_", "", FitField::A_err, true},
    {FitField::A_err, "A_", "_err", FitField::A_err, false},
    {FitField::alpha, "alpha_", "", FitField::alpha_err, true},
    {FitField::alpha_err, "alpha_", "_err", FitField::alpha_err, false},
    {FitField::alpha_fixed, "alpha_", "_fixed", FitField::alpha_fixed, false},
    {FitField::r2, "R2_", "", FitField::r2, true},
    {FitField::chi2, "chi2_", "", FitField::chi2, false},
    {FitField::ok, "ok_", "", FitField::ok, false},
};

/// The column's name for QUANTITY ("mu", "phi").
std::string fit_column_name(const FitColumn& column, std::string_view quantity);

/// Whether FIELD is a yes/no of the fit (alpha_fixed, ok), not one of its numbers.
constexpr bool is_fit_flag(FitField field) {
  return field == FitField::alpha_fixed || field == FitField::ok;
}

/// The number FIELD of FIT (a flag: 1 or 0).
double fit_number(const PowerLawFit& fit, FitField field);

/// The yes/no FIELD of FIT (alpha_fixed or ok); false for the other fields.
bool fit_flag(const PowerLawFit& fit, FitField field);

/// The messages of a state's fits: "mu: ...; phi: ..." (a quantity without one left out).
std::string fit_message(const StateFit& fit);

}  // namespace rheo::analysis_detail

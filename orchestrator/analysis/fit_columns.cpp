// The fit columns' names and values, and the combined message of a state's fits.
#include "fit_columns.hpp"

namespace rheo::analysis_detail {

std::string fit_column_name(const FitColumn& column, std::string_view quantity) {
  std::string name = column.prefix;
  name += quantity;
  name += column.suffix;
  return name;
}

double fit_number(const PowerLawFit& fit, FitField field) {
  switch (field) {
    case FitField::c:
      return fit.c;
    case FitField::c_err:
      return fit.c_err;
    case FitField::A:
      return fit.A;
    case FitField::A_err:
      return fit.A_err;
    case FitField::alpha:
      return fit.alpha;
    case FitField::alpha_err:
      return fit.alpha_err;
    case FitField::r2:
      return fit.r2;
    case FitField::chi2:
      return fit.chi2_per_dof;
    case FitField::alpha_fixed:
    case FitField::ok:
      return fit_flag(fit, field) ? 1 : 0;
  }
  return 0;
}

bool fit_flag(const PowerLawFit& fit, FitField field) {
  if (field == FitField::alpha_fixed) return fit.alpha_fixed;
  if (field == FitField::ok) return fit.ok;
  return false;
}

std::string fit_message(const StateFit& fit) {
  std::string message;
  for (const FitQuantity& q : kFitQuantities) {
    const PowerLawFit& pl = fit.*q.fit;
    if (pl.message.empty()) continue;
    if (!message.empty()) message += "; ";
    message += std::string(q.name) + ": " + pl.message;
  }
  return message;
}

}  // namespace rheo::analysis_detail

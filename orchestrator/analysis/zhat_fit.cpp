// fit_zhat: Z - Z_J(P, N) = A_Z (P^-1/2 I)^alpha_Z per (P, N) state (the paper's Z-hat).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "rheo/analysis.hpp"

namespace rheo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool same_state(double P1, long long N1, double P2, long long N2) {
  return N1 == N2 && std::fabs(P1 - P2) <= 1e-9 * std::max(std::fabs(P1), std::fabs(P2));
}

}  // namespace

std::vector<ZhatFit> fit_zhat(const std::vector<ZhatPoint>& points,
                              const std::vector<JammingReference>& references,
                              bool include_unusable) {
  // States in (P, N) order, each with its points.
  std::vector<std::pair<std::pair<double, long long>, std::vector<const ZhatPoint*>>> states;
  for (const ZhatPoint& p : points) {
    auto it = std::find_if(states.begin(), states.end(), [&](const auto& s) {
      return same_state(s.first.first, s.first.second, p.P, p.N);
    });
    if (it == states.end()) {
      states.push_back({{p.P, p.N}, {}});
      it = states.end() - 1;
    }
    it->second.push_back(&p);
  }
  std::sort(states.begin(), states.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });

  std::vector<ZhatFit> out;
  for (const auto& [key, members] : states) {
    ZhatFit f;
    f.P = key.first;
    f.N = key.second;
    f.fit.ok = false;
    const auto ref = std::find_if(references.begin(), references.end(),
                                  [&](const auto& r) { return same_state(r.P, r.N, f.P, f.N); });
    std::vector<double> x, Z, err;
    for (const ZhatPoint* p : members) {
      if (!include_unusable && !p->usable) continue;
      if (!(std::isfinite(p->I) && p->I > 0 && std::isfinite(p->Z))) continue;
      x.push_back(zhat_x(p->P, p->I));
      Z.push_back(p->Z);
      err.push_back(p->Z_err);
    }
    f.n_points = static_cast<int>(x.size());
    if (!x.empty()) {
      f.x_min = *std::min_element(x.begin(), x.end());
      f.x_max = *std::max_element(x.begin(), x.end());
    }
    if (ref == references.end() || ref->n_jammed < 1 || !std::isfinite(ref->Z_J)) {
      f.Z_J = f.Z_J_err = kNaN;
      if (ref == references.end() || ref->n_realizations == 0) {
        f.message =
            "no jamming reference: the state has no isotropic job (add "
            "\"isotropic\": true to it in the campaign)";
      } else {
        f.message = "no jamming reference: none of the state's " +
                    std::to_string(ref->n_realizations) + " isotropic jobs has jammed (" +
                    std::to_string(ref->n_failed) +
                    " failed: did not jam in run.max_steps; the others are still open)";
      }
      out.push_back(f);
      continue;
    }
    f.Z_J = ref->Z_J;
    f.Z_J_err = ref->Z_J_err;
    f.n_jamming = ref->n_jammed;
    const bool weighted = !err.empty() && std::all_of(err.begin(), err.end(), [](double e) {
      return std::isfinite(e) && e > 0;
    });
    const std::vector<double> y_err = weighted ? err : std::vector<double>{};
    auto fit_with = [&](double Z_J) {
      std::vector<double> y(Z.size());
      for (std::size_t i = 0; i < Z.size(); ++i) y[i] = Z[i] - Z_J;
      return fit_power_law_no_constant(x, y, y_err);
    };
    f.fit = fit_with(f.Z_J);
    f.ok = f.fit.ok;
    std::string notes;
    if (f.fit.ok && std::isfinite(f.Z_J_err) && f.Z_J_err > 0) {
      const PowerLawFit up = fit_with(f.Z_J + f.Z_J_err), down = fit_with(f.Z_J - f.Z_J_err);
      if (up.ok && down.ok) {
        f.shift_A = std::fabs(up.A - down.A) / 2;
        f.shift_alpha = std::fabs(up.alpha - down.alpha) / 2;
        f.fit.A_err = std::hypot(f.fit.A_err, f.shift_A);
        f.fit.alpha_err = std::hypot(f.fit.alpha_err, f.shift_alpha);
      }
    } else if (f.fit.ok) {
      notes =
          "Z_J from one jammed realization: its error is unknown and not in the parameter "
          "errors";
    }
    if (f.fit.ok && !weighted) {
      notes +=
          std::string(notes.empty() ? "" : "; ") + "unweighted (a point has no positive Z error)";
    }
    f.message = f.fit.message;
    if (!notes.empty()) f.message += (f.message.empty() ? "" : "; ") + notes;
    out.push_back(f);
  }
  return out;
}

}  // namespace rheo

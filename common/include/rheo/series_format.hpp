#pragma once
// The time-series file a worker writes in its job directory (series.csv) and the orchestrator
// imports. Format (docs/worker-protocol.md, "Time series"): UTF-8 CSV, one header line naming
// the columns below in this order, then one line per sample, '.'-decimal numbers written with
// enough digits to round-trip (%.17g), no quoting, '\n' line ends. Samples are in increasing
// `step`; a resumed run continues the same file with no gap and no duplicate.
#include <array>
#include <string_view>

namespace rheo {

/// Every column of series.csv, in file order. The first three are the sample's clock; the rest
/// are observables (docs/physics.md gives the formulas):
///   shear_rate  engineering shear rate g = sqrt(2 D:D)
///   gdot_paper  the paper's strain rate (1/2) sqrt(2 D:D) = g/2
///   I           standard inertial number g dbar sqrt(rho_p/P)
///   I_paper     the paper's formula gdot_paper (dbar/2) sqrt(rho_p/P) = I/4
///   mu          sigma:D / (2 gdot_paper P)
///   N1_P, N0_P  tensorial normal stress difference ratios
///   pressure    measured pressure -tr(sigma)/3 (tension-positive sigma)
///   tau         mu * pressure;  N1, N0: N1_P * pressure, N0_P * pressure
///   phi         volume fraction; Z coordination number; a_c fabric anisotropy sqrt(3/2 a:a)
///   fabric_*    components of the deviatoric fabric tensor a = 15/2 dev<n n>
///   beta        vorticity parameter (|beta| = 1 in simple shear)
///   ke          kinetic energy per particle
///   lx..yz      box lengths and tilts (LAMMPS convention, as the box is after any flip)
///   sigma_*     Cauchy stress components (tension positive)
inline constexpr std::array<std::string_view, 38> kSeriesColumns{
    "step",      "time",      "strain", "shear_rate", "gdot_paper", "I",         "I_paper",
    "mu",        "N1_P",      "N0_P",   "pressure",   "tau",        "N1",        "N0",
    "phi",       "Z",         "a_c",    "fabric_xx",  "fabric_yy",  "fabric_zz", "fabric_xy",
    "fabric_xz", "fabric_yz", "beta",   "ke",         "lx",         "ly",        "lz",
    "xy",        "xz",        "yz",     "sigma_xx",   "sigma_yy",   "sigma_zz",  "sigma_xy",
    "sigma_xz",  "sigma_yz",  "D_trace"};

/// The observables that get steady-state statistics in the `result` event and in the `runs`
/// view (mean X, variance X_var, standard error X_err), in this order.
inline constexpr std::array<std::string_view, 21> kStatObservables{
    "I",    "I_paper", "shear_rate", "gdot_paper", "mu",  "phi",     "Z",
    "a_c",  "N1_P",    "N0_P",       "pressure",   "tau", "N1",      "N0",
    "beta", "ke",      "lx",         "ly",         "lz",  "D_trace", "trD_g"};

}  // namespace rheo

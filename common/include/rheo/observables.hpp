#pragma once
// Pure functions computing the paper's observables from box matrices and stress tensors.
// Conventions (docs/physics.md): h has the cell vectors as columns,
//   a = (lx, 0, 0), b = (xy, ly, 0), c = (xz, yz, lz)   (LAMMPS restricted triclinic);
// sigma is the Cauchy stress, tension positive (= minus the LAMMPS pressure tensor).
// The velocity gradient is L[i][j] = dv_i/dx_j, so simple shear dv_x/dy = g is L[0][1] = g.
#include <array>

namespace rheo {

using Mat3 = std::array<std::array<double, 3>, 3>;  ///< row-major: m[row][col]
using Vec3 = std::array<double, 3>;

/// A LAMMPS box shape: lengths and tilts.
struct Cell {
  double lx = 0, ly = 0, lz = 0, xy = 0, xz = 0, yz = 0;
};

/// Box matrix with the cell vectors as columns:
///   [[lx, xy, xz], [0, ly, yz], [0, 0, lz]].
Mat3 box_matrix(const Cell& cell);

/// Undoes flips: expresses CURRENT in the lattice basis closest to PREVIOUS_UNWRAPPED, i.e.
/// adds whole multiples of a (and b) to b and c so that the tilts are continuous. The result
/// may have |xy| > lx/2 etc.; it is the cell a flip-free box would have. Lengths are CURRENT's.
/// Exact as long as no tilt changes by more than half a box length between the two cells.
/// Throws std::invalid_argument if CURRENT's lx or ly is not > 0.
/// Start the chain with the first sampled cell as its own unwrapped cell, then feed each new
/// LAMMPS cell with the previous result.
Cell unwrap_cell(const Cell& previous_unwrapped, const Cell& current);

/// Velocity gradient L = hdot h^-1 from two unwrapped cells DT apart (central quantity:
/// finite difference over the interval, evaluated at the midpoint h = (h0 + h1)/2).
/// Throws std::invalid_argument if dt is not > 0 and finite, std::domain_error if the
/// midpoint cell is singular.
Mat3 velocity_gradient(const Cell& before, const Cell& after, double dt);

struct RateDecomposition {
  Mat3 D{};         ///< (L + L^T) / 2
  Mat3 W{};         ///< (L - L^T) / 2
  double g = 0;     ///< engineering shear rate sqrt(2 D:D)
  double gdot = 0;  ///< the paper's strain rate g / 2
};
RateDecomposition decompose(const Mat3& L);

struct FlowObservables {
  double mu = 0;        ///< sigma:D / (2 gdot P)
  double N1_P = 0;      ///< sigma:(DW - WD) / (2 gdot^2 P)
  double N0_P = 0;      ///< -3/(2 gdot^2 P) sigma:(D^2 - tr(D^2)/3 I)
  double beta = 0;      ///< (1/gdot) (W:G)/(G:G), G = d3 d1 - d1 d3; +-1 in simple shear
  double pressure = 0;  ///< -tr(sigma)/3
  double I = 0;         ///< g dbar sqrt(rho_p / P)
  double I_paper = 0;   ///< gdot (dbar/2) sqrt(rho_p / P)
};

/// All rate/stress observables. P is the measured pressure -tr(sigma)/3 (always reported).
/// NaN rules (never inf, never a throw):
///   - mu, N1_P, N0_P, beta are NaN unless gdot > 0 and P > 0 (both finite);
///   - I and I_paper are NaN unless P > 0 (finite); they are 0 when gdot is 0.
/// beta's sign: the eigenvectors' signs are arbitrary, so G is oriented such that its xy
/// component is positive (falling back to yz, then zx, when that component vanishes). Then
/// simple shear dv_x/dy = g > 0 (L[0][1] > 0) gives beta = +1, dv_x/dy < 0 gives -1, pure
/// planar extension gives 0. Classify with |beta|. Without WITH_BETA beta is NaN (it needs an
/// eigen-decomposition, most of the cost).
FlowObservables flow_observables(const Mat3& sigma, const RateDecomposition& rates,
                                 double mean_diameter, double rho_p, bool with_beta = true);

/// Calls SET(name, value) for the rate and stress observables that per-sample series rows and
/// steady-state headline values share, under their series.csv / database names: shear_rate,
/// gdot_paper, I, I_paper, mu, N1_P, N0_P, pressure, tau, N1, N0, beta.
template <class Set>
void visit_flow_values(const RateDecomposition& rates, const FlowObservables& flow, Set&& set) {
  set("shear_rate", rates.g);
  set("gdot_paper", rates.gdot);
  set("I", flow.I);
  set("I_paper", flow.I_paper);
  set("mu", flow.mu);
  set("N1_P", flow.N1_P);
  set("N0_P", flow.N0_P);
  set("pressure", flow.pressure);
  set("tau", flow.mu * flow.pressure);
  set("N1", flow.N1_P * flow.pressure);
  set("N0", flow.N0_P * flow.pressure);
  set("beta", flow.beta);
}

/// Cauchy stress (tension positive) from the LAMMPS pressure tensor components
/// (compute pressure: pxx, pyy, pzz, pxy, pxz, pyz): sigma = -p.
Mat3 stress_from_lammps_pressure(double pxx, double pyy, double pzz, double pxy, double pxz,
                                 double pyz);

/// Fabric anisotropy a_c = sqrt(3/2 a':a') with a' the deviatoric part of the (symmetric)
/// fabric tensor a. For an already deviatoric a (LAMMPS compute fabric) a' = a; an isotropic
/// fabric (any multiple of I) gives 0.
double fabric_anisotropy(const Mat3& a);

/// Volume fraction (pi/6) sum d^3 / V given sum_d3 = sum of d_i^3.
double volume_fraction(double sum_d3, double volume);

/// Cell volume lx*ly*lz (= det h; tilts do not change it).
double cell_volume(const Cell& cell);

/// Smallest height of the cell (distance between opposite faces), for the box guard:
/// min(V/|b x c|, V/|c x a|, V/|a x b|). Meaningful for wrapped or unwrapped cells alike
/// (for the box guard pass the wrapped LAMMPS cell: its heights are the largest).
double min_cell_height(const Cell& cell);

/// Symmetric 3x3 eigen-decomposition (cyclic Jacobi): eigenvalues in decreasing order,
/// eigenvectors as rows. Only the symmetric part of M is used.
struct Eigen3 {
  std::array<double, 3> values{};
  Mat3 vectors{};  ///< vectors[i] is the unit eigenvector of values[i]
};
Eigen3 symmetric_eigen(const Mat3& m);

// Small tensor helpers used by the above and by tests.
Mat3 matmul(const Mat3& a, const Mat3& b);
Mat3 transpose(const Mat3& a);
Mat3 inverse(const Mat3& a);                    ///< throws std::domain_error if singular
double contract(const Mat3& a, const Mat3& b);  ///< a:b = sum a_ij b_ij
double trace(const Mat3& a);
double determinant(const Mat3& a);
Mat3 identity3();
Mat3 add(const Mat3& a, const Mat3& b);
Mat3 subtract(const Mat3& a, const Mat3& b);
Mat3 scale(const Mat3& a, double s);
Mat3 outer(const Vec3& u, const Vec3& v);  ///< (u v)_ij = u_i v_j
Mat3 deviator(const Mat3& a);              ///< a - tr(a)/3 I
Vec3 cross(const Vec3& u, const Vec3& v);
double dot(const Vec3& u, const Vec3& v);
double norm(const Vec3& u);

}  // namespace rheo

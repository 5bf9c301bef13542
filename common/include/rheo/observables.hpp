#pragma once
// Pure functions computing the paper's observables from box matrices and stress tensors.
// Conventions (../shared/physics.md): h has the cell vectors as columns,
//   a = (lx, 0, 0), b = (xy, ly, 0), c = (xz, yz, lz)   (LAMMPS restricted triclinic);
// sigma is the Cauchy stress, tension positive (= minus the LAMMPS pressure tensor).
#include <array>

namespace rheo {

using Mat3 = std::array<std::array<double, 3>, 3>;  ///< row-major: m[row][col]

/// A LAMMPS box shape: lengths and tilts.
struct Cell {
  double lx = 0, ly = 0, lz = 0, xy = 0, xz = 0, yz = 0;
};

/// Box matrix with the cell vectors as columns.
Mat3 box_matrix(const Cell& cell);

/// Undoes flips: expresses CURRENT in the lattice basis closest to PREVIOUS_UNWRAPPED, i.e.
/// adds whole multiples of a (and b) to b and c so that the tilts are continuous. The result
/// may have |xy| > lx/2 etc.; it is the cell a flip-free box would have.
Cell unwrap_cell(const Cell& previous_unwrapped, const Cell& current);

/// Velocity gradient L = hdot h^-1 from two unwrapped cells DT apart (central quantity:
/// finite difference over the interval, evaluated at the midpoint h = (h0 + h1)/2).
Mat3 velocity_gradient(const Cell& before, const Cell& after, double dt);

struct RateDecomposition {
  Mat3 D{};          ///< (L + L^T) / 2
  Mat3 W{};          ///< (L - L^T) / 2
  double g = 0;      ///< engineering shear rate sqrt(2 D:D)
  double gdot = 0;   ///< the paper's strain rate g / 2
};
RateDecomposition decompose(const Mat3& L);

struct FlowObservables {
  double mu = 0;       ///< sigma:D / (2 gdot P)
  double N1_P = 0;     ///< sigma:(DW - WD) / (2 gdot^2 P)
  double N0_P = 0;     ///< -3/(2 gdot^2 P) sigma:(D^2 - tr(D^2)/3 I)
  double beta = 0;     ///< (1/gdot) (W:G)/(G:G), G = d3 d1 - d1 d3; +-1 in simple shear
  double pressure = 0; ///< -tr(sigma)/3
  double I = 0;        ///< g dbar sqrt(rho_p / P)
  double I_paper = 0;  ///< gdot (dbar/2) sqrt(rho_p / P)
};

/// All rate/stress observables. P is the measured pressure -tr(sigma)/3. When gdot is 0 (or
/// not finite) the ratios are NaN, never inf or a crash.
FlowObservables flow_observables(const Mat3& sigma, const RateDecomposition& rates,
                                 double mean_diameter, double rho_p);

/// Deviatoric fabric anisotropy a_c = sqrt(3/2 a:a) of a (symmetric) fabric tensor a.
double fabric_anisotropy(const Mat3& a);

/// Volume fraction (pi/6) sum d^3 / V given sum_d3 = sum of d_i^3.
double volume_fraction(double sum_d3, double volume);

/// Cell volume lx*ly*lz.
double cell_volume(const Cell& cell);

/// Smallest height of the cell (distance between opposite faces), for the box guard.
double min_cell_height(const Cell& cell);

/// Symmetric 3x3 eigen-decomposition: eigenvalues in decreasing order, eigenvectors as rows.
struct Eigen3 {
  std::array<double, 3> values{};
  Mat3 vectors{};  ///< vectors[i] is the unit eigenvector of values[i]
};
Eigen3 symmetric_eigen(const Mat3& m);

// Small tensor helpers used by the above and by tests.
Mat3 matmul(const Mat3& a, const Mat3& b);
Mat3 transpose(const Mat3& a);
Mat3 inverse(const Mat3& a);  ///< throws std::domain_error if singular
double contract(const Mat3& a, const Mat3& b);  ///< a:b = sum a_ij b_ij
double trace(const Mat3& a);

}  // namespace rheo

#include "rheo/observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rheo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool positive_finite(double x) {
  return std::isfinite(x) && x > 0;
}

Vec3 column(const Mat3& m, int j) {
  return {m[0][j], m[1][j], m[2][j]};
}

}  // namespace

Mat3 matmul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i][j] += a[i][k] * b[k][j];
  return r;
}

Mat3 transpose(const Mat3& a) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[j][i];
  return r;
}

double determinant(const Mat3& a) {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
         a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

Mat3 inverse(const Mat3& a) {
  const double det = determinant(a);
  double row_norms = 1;
  for (const auto& row : a)
    row_norms *= std::sqrt(row[0] * row[0] + row[1] * row[1] + row[2] * row[2]);
  if (!std::isfinite(det) || row_norms == 0 ||
      std::abs(det) <= 64 * std::numeric_limits<double>::epsilon() * row_norms)
    throw std::domain_error("inverse: matrix is singular (det = " + std::to_string(det) + ")");
  Mat3 r{};
  r[0][0] = (a[1][1] * a[2][2] - a[1][2] * a[2][1]) / det;
  r[0][1] = (a[0][2] * a[2][1] - a[0][1] * a[2][2]) / det;
  r[0][2] = (a[0][1] * a[1][2] - a[0][2] * a[1][1]) / det;
  r[1][0] = (a[1][2] * a[2][0] - a[1][0] * a[2][2]) / det;
  r[1][1] = (a[0][0] * a[2][2] - a[0][2] * a[2][0]) / det;
  r[1][2] = (a[0][2] * a[1][0] - a[0][0] * a[1][2]) / det;
  r[2][0] = (a[1][0] * a[2][1] - a[1][1] * a[2][0]) / det;
  r[2][1] = (a[0][1] * a[2][0] - a[0][0] * a[2][1]) / det;
  r[2][2] = (a[0][0] * a[1][1] - a[0][1] * a[1][0]) / det;
  return r;
}

double contract(const Mat3& a, const Mat3& b) {
  double s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += a[i][j] * b[i][j];
  return s;
}

double trace(const Mat3& a) {
  return a[0][0] + a[1][1] + a[2][2];
}

Mat3 identity3() {
  return Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
}

Mat3 add(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][j] + b[i][j];
  return r;
}

Mat3 subtract(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][j] - b[i][j];
  return r;
}

Mat3 scale(const Mat3& a, double s) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][j] * s;
  return r;
}

Mat3 outer(const Vec3& u, const Vec3& v) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = u[i] * v[j];
  return r;
}

Mat3 deviator(const Mat3& a) {
  return subtract(a, scale(identity3(), trace(a) / 3));
}

Vec3 cross(const Vec3& u, const Vec3& v) {
  return {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
}

double dot(const Vec3& u, const Vec3& v) {
  return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
}

double norm(const Vec3& u) {
  return std::sqrt(dot(u, u));
}

Mat3 box_matrix(const Cell& c) {
  return Mat3{{{c.lx, c.xy, c.xz}, {0, c.ly, c.yz}, {0, 0, c.lz}}};
}

Cell unwrap_cell(const Cell& previous_unwrapped, const Cell& current) {
  if (!positive_finite(current.lx) || !positive_finite(current.ly))
    throw std::invalid_argument(
        "unwrap_cell: current cell lengths must be > 0, found lx = " + std::to_string(current.lx) +
        ", ly = " + std::to_string(current.ly));
  Cell u = current;
  // b' = b + m a: xy' = xy + m lx.
  const double m = std::round((previous_unwrapped.xy - current.xy) / current.lx);
  u.xy = current.xy + m * current.lx;
  // c' = c + p a + q b': yz' = yz + q ly, xz' = xz + p lx + q xy'.
  const double q = std::round((previous_unwrapped.yz - current.yz) / current.ly);
  u.yz = current.yz + q * current.ly;
  const double xz_after_q = current.xz + q * u.xy;
  const double p = std::round((previous_unwrapped.xz - xz_after_q) / current.lx);
  u.xz = xz_after_q + p * current.lx;
  return u;
}

Mat3 velocity_gradient(const Cell& before, const Cell& after, double dt) {
  if (!positive_finite(dt))
    throw std::invalid_argument("velocity_gradient: dt must be > 0, found " + std::to_string(dt));
  const Mat3 h0 = box_matrix(before);
  const Mat3 h1 = box_matrix(after);
  const Mat3 hdot = scale(subtract(h1, h0), 1 / dt);
  const Mat3 h_mid = scale(add(h0, h1), 0.5);
  return matmul(hdot, inverse(h_mid));
}

RateDecomposition decompose(const Mat3& L) {
  RateDecomposition r;
  const Mat3 Lt = transpose(L);
  r.D = scale(add(L, Lt), 0.5);
  r.W = scale(subtract(L, Lt), 0.5);
  r.g = std::sqrt(2 * contract(r.D, r.D));
  r.gdot = r.g / 2;
  return r;
}

namespace {

/// Vorticity parameter with the orientation convention documented in the header.
double vorticity_parameter(const RateDecomposition& rates) {
  const Eigen3 e = symmetric_eigen(rates.D);
  const Vec3& d1 = e.vectors[0];
  const Vec3& d3 = e.vectors[2];
  Mat3 G = subtract(outer(d3, d1), outer(d1, d3));
  // G is antisymmetric with unit axial vector +-(d1 x d3); pick the sign on the component
  // along z (the vorticity axis of the imposed xy shear), then x, then y.
  constexpr double kVanishing = 1e-9;
  double orientation = G[0][1];
  if (std::abs(orientation) < kVanishing) orientation = G[1][2];
  if (std::abs(orientation) < kVanishing) orientation = G[2][0];
  if (orientation < 0) G = scale(G, -1);
  return contract(rates.W, G) / contract(G, G) / rates.gdot;
}

}  // namespace

FlowObservables flow_observables(const Mat3& sigma, const RateDecomposition& rates,
                                 double mean_diameter, double rho_p, bool with_beta) {
  FlowObservables o;
  const double P = -trace(sigma) / 3;
  o.pressure = P;
  const bool pressure_ok = positive_finite(P);
  if (pressure_ok && std::isfinite(rates.g)) {
    const double root = std::sqrt(rho_p / P);
    o.I = rates.g * mean_diameter * root;
    o.I_paper = rates.gdot * (mean_diameter / 2) * root;
  } else {
    o.I = o.I_paper = kNaN;
  }
  if (!pressure_ok || !positive_finite(rates.gdot)) {
    o.mu = o.N1_P = o.N0_P = o.beta = kNaN;
    return o;
  }
  const double gdot = rates.gdot;
  o.mu = contract(sigma, rates.D) / (2 * gdot * P);
  const Mat3 D2 = matmul(rates.D, rates.D);
  const Mat3 D2_dev = deviator(D2);
  o.N0_P = -3 / (2 * gdot * gdot * P) * contract(sigma, D2_dev);
  const Mat3 commutator = subtract(matmul(rates.D, rates.W), matmul(rates.W, rates.D));
  o.N1_P = contract(sigma, commutator) / (2 * gdot * gdot * P);
  o.beta = with_beta ? vorticity_parameter(rates) : kNaN;
  return o;
}

Mat3 stress_from_lammps_pressure(double pxx, double pyy, double pzz, double pxy, double pxz,
                                 double pyz) {
  return Mat3{{{-pxx, -pxy, -pxz}, {-pxy, -pyy, -pyz}, {-pxz, -pyz, -pzz}}};
}

double fabric_anisotropy(const Mat3& a) {
  const Mat3 sym = scale(add(a, transpose(a)), 0.5);
  const Mat3 dev = deviator(sym);
  return std::sqrt(1.5 * contract(dev, dev));
}

double volume_fraction(double sum_d3, double volume) {
  return std::numbers::pi / 6 * sum_d3 / volume;
}

double cell_volume(const Cell& cell) {
  return cell.lx * cell.ly * cell.lz;
}

double min_cell_height(const Cell& cell) {
  const Mat3 h = box_matrix(cell);
  const Vec3 a = column(h, 0), b = column(h, 1), c = column(h, 2);
  const double volume = std::abs(dot(a, cross(b, c)));
  const double h_a = volume / norm(cross(b, c));
  const double h_b = volume / norm(cross(c, a));
  const double h_c = volume / norm(cross(a, b));
  return std::min({h_a, h_b, h_c});
}

Eigen3 symmetric_eigen(const Mat3& m) {
  Mat3 a = scale(add(m, transpose(m)), 0.5);
  Mat3 v = identity3();  // columns accumulate the eigenvectors
  for (int sweep = 0; sweep < 64; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off == 0 || off <= 1e-32 * diag) break;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        // Rotation annihilating a[p][q] (Golub & Van Loan, symmetric Schur).
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t =
            (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1);
        const double s = t * c;
        for (int k = 0; k < 3; ++k) {  // a <- a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // a <- J^T a
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        a[p][q] = a[q][p] = 0;
        for (int k = 0; k < 3; ++k) {  // v <- v J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int i, int j) { return a[i][i] > a[j][j]; });
  Eigen3 e;
  for (int r = 0; r < 3; ++r) {
    const int idx = order[r];
    e.values[r] = a[idx][idx];
    e.vectors[r] = column(v, idx);
  }
  return e;
}

}  // namespace rheo

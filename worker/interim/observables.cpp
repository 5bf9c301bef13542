#include "rheo/observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace rheo {

Mat3 box_matrix(const Cell& c) {
  return Mat3{{{c.lx, c.xy, c.xz}, {0, c.ly, c.yz}, {0, 0, c.lz}}};
}

Cell unwrap_cell(const Cell& prev, const Cell& cur) {
  Cell out = cur;
  const double n = std::nearbyint((prev.yz - cur.yz) / cur.ly);
  out.yz = cur.yz + n * cur.ly;
  const double xz_after_b = cur.xz + n * cur.xy;
  out.xz = xz_after_b + std::nearbyint((prev.xz - xz_after_b) / cur.lx) * cur.lx;
  out.xy = cur.xy + std::nearbyint((prev.xy - cur.xy) / cur.lx) * cur.lx;
  return out;
}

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

Mat3 inverse(const Mat3& m) {
  const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                     m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                     m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  if (det == 0 || !std::isfinite(det)) throw std::domain_error("inverse: singular matrix");
  Mat3 r{};
  r[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) / det;
  r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) / det;
  r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det;
  r[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) / det;
  r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) / det;
  r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det;
  r[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) / det;
  r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) / det;
  r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det;
  return r;
}

double contract(const Mat3& a, const Mat3& b) {
  double s = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s += a[i][j] * b[i][j];
  return s;
}

double trace(const Mat3& a) { return a[0][0] + a[1][1] + a[2][2]; }

Mat3 velocity_gradient(const Cell& before, const Cell& after, double dt) {
  const Mat3 h0 = box_matrix(before), h1 = box_matrix(after);
  Mat3 hdot{}, mid{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      hdot[i][j] = (h1[i][j] - h0[i][j]) / dt;
      mid[i][j] = 0.5 * (h1[i][j] + h0[i][j]);
    }
  return matmul(hdot, inverse(mid));
}

RateDecomposition decompose(const Mat3& L) {
  RateDecomposition r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r.D[i][j] = 0.5 * (L[i][j] + L[j][i]);
      r.W[i][j] = 0.5 * (L[i][j] - L[j][i]);
    }
  r.g = std::sqrt(2.0 * contract(r.D, r.D));
  r.gdot = 0.5 * r.g;
  return r;
}

Eigen3 symmetric_eigen(const Mat3& m) {
  Mat3 a = m;
  Mat3 v{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    if (off < 1e-300) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  Eigen3 e;
  std::array<int, 3> order{0, 1, 2};
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      if (a[order[j]][order[j]] > a[order[i]][order[i]]) std::swap(order[i], order[j]);
  for (int i = 0; i < 3; ++i) {
    e.values[i] = a[order[i]][order[i]];
    for (int k = 0; k < 3; ++k) e.vectors[i][k] = v[k][order[i]];
  }
  return e;
}

FlowObservables flow_observables(const Mat3& sigma, const RateDecomposition& r,
                                 double mean_diameter, double rho_p) {
  FlowObservables f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.pressure = -trace(sigma) / 3.0;
  const double P = f.pressure;
  f.I = r.g * mean_diameter * std::sqrt(rho_p / P);
  f.I_paper = r.gdot * 0.5 * mean_diameter * std::sqrt(rho_p / P);
  if (!(r.gdot > 0) || !std::isfinite(r.gdot)) {
    f.mu = f.N1_P = f.N0_P = f.beta = nan;
    return f;
  }
  const Mat3 D2 = matmul(r.D, r.D);
  Mat3 dev = D2;
  const double tr3 = trace(D2) / 3.0;
  for (int i = 0; i < 3; ++i) dev[i][i] -= tr3;
  const Mat3 DW = matmul(r.D, r.W), WD = matmul(r.W, r.D);
  Mat3 comm{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) comm[i][j] = DW[i][j] - WD[i][j];
  f.mu = contract(sigma, r.D) / (2 * r.gdot * P);
  f.N0_P = -3.0 / (2 * r.gdot * r.gdot * P) * contract(sigma, dev);
  f.N1_P = 1.0 / (2 * r.gdot * r.gdot * P) * contract(sigma, comm);
  const Eigen3 e = symmetric_eigen(r.D);
  const auto& d1 = e.vectors[0];
  const auto& d3 = e.vectors[2];
  Mat3 G{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) G[i][j] = d3[i] * d1[j] - d1[i] * d3[j];
  f.beta = contract(r.W, G) / contract(G, G) / r.gdot;
  return f;
}

double fabric_anisotropy(const Mat3& a) { return std::sqrt(1.5 * contract(a, a)); }

double volume_fraction(double sum_d3, double volume) {
  return std::numbers::pi / 6.0 * sum_d3 / volume;
}

double cell_volume(const Cell& c) { return c.lx * c.ly * c.lz; }

double min_cell_height(const Cell& c) {
  const double V = cell_volume(c);
  // a = (lx,0,0), b = (xy,ly,0), c = (xz,yz,lz)
  auto norm = [](double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); };
  const double bxc = norm(c.ly * c.lz, -c.xy * c.lz, c.xy * c.yz - c.ly * c.xz);
  const double cxa = norm(0, c.xz * 0 + c.lz * c.lx, -c.yz * c.lx);
  const double h_a = V / bxc, h_b = V / cxa, h_c = c.lz;
  return std::min({h_a, h_b, h_c});
}

}  // namespace rheo

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "rheo/observables.hpp"

using namespace rheo;

namespace {

Mat3 zero3() {
  return Mat3{};
}

/// A generic symmetric stress with distinct normal components (tension positive, P > 0).
Mat3 sample_stress() {
  return Mat3{{{-1.0, 0.3, 0.05}, {0.3, -1.2, -0.02}, {0.05, -0.02, -0.9}}};
}

/// Rotation about axis (unit) by angle.
Mat3 rotation(Vec3 axis, double angle) {
  const double n = norm(axis);
  for (double& x : axis) x /= n;
  const double c = std::cos(angle), s = std::sin(angle);
  const Mat3 K{{{0, -axis[2], axis[1]}, {axis[2], 0, -axis[0]}, {-axis[1], axis[0], 0}}};
  return add(add(identity3(), scale(K, s)), scale(matmul(K, K), 1 - c));
}

Mat3 rotate(const Mat3& R, const Mat3& m) {
  return matmul(matmul(R, m), transpose(R));
}

void expect_mat_near(const Mat3& a, const Mat3& b, double tol) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(a[i][j], b[i][j], tol) << "[" << i << "][" << j << "]";
}

/// What LAMMPS does with `flip yes`: keeps each tilt within half the box length by
/// replacing c with c -+ b (yz, and xz with it), c with c -+ a (xz), b with b -+ a (xy).
Cell lammps_flip(Cell c) {
  while (c.yz > c.ly / 2) c.yz -= c.ly, c.xz -= c.xy;
  while (c.yz < -c.ly / 2) c.yz += c.ly, c.xz += c.xy;
  while (c.xz > c.lx / 2) c.xz -= c.lx;
  while (c.xz < -c.lx / 2) c.xz += c.lx;
  while (c.xy > c.lx / 2) c.xy -= c.lx;
  while (c.xy < -c.lx / 2) c.xy += c.lx;
  return c;
}

/// Integers (m, q, p) with b_wrapped = b_true - m a, c_wrapped = c_true - q b_true - p a.
std::array<long, 3> lattice_offsets(const Cell& truth, const Cell& wrapped) {
  const long m = std::lround((truth.xy - wrapped.xy) / truth.lx);
  const long q = std::lround((truth.yz - wrapped.yz) / truth.ly);
  const long p =
      std::lround((truth.xz - static_cast<double>(q) * truth.xy - wrapped.xz) / truth.lx);
  return {m, q, p};
}

Cell cell_from_matrix(const Mat3& h) {
  return Cell{h[0][0], h[1][1], h[2][2], h[0][1], h[0][2], h[1][2]};
}

}  // namespace

TEST(Observables, BoxMatrixHasCellVectorsAsColumns) {
  const Cell c{2, 3, 4, 0.5, -0.25, 0.75};
  const Mat3 h = box_matrix(c);
  expect_mat_near(h, Mat3{{{2, 0.5, -0.25}, {0, 3, 0.75}, {0, 0, 4}}}, 0);
  EXPECT_DOUBLE_EQ(cell_volume(c), 24);
  EXPECT_NEAR(determinant(h), 24, 1e-12);
}

TEST(Observables, TensorHelpers) {
  const Mat3 a{{{2, 1, 0}, {0, 3, 1}, {1, 0, 4}}};
  expect_mat_near(matmul(a, inverse(a)), identity3(), 1e-14);
  expect_mat_near(matmul(inverse(a), a), identity3(), 1e-14);
  EXPECT_DOUBLE_EQ(trace(a), 9);
  EXPECT_DOUBLE_EQ(contract(a, identity3()), 9);
  EXPECT_DOUBLE_EQ(contract(a, a), 4 + 1 + 9 + 1 + 1 + 16);
  expect_mat_near(transpose(transpose(a)), a, 0);
  EXPECT_NEAR(trace(deviator(a)), 0, 1e-15);
  const Mat3 singular{{{1, 2, 3}, {2, 4, 6}, {0, 0, 1}}};
  EXPECT_THROW(inverse(singular), std::domain_error);
  EXPECT_THROW(inverse(zero3()), std::domain_error);
  const Vec3 x{1, 0, 0}, y{0, 1, 0};
  const Vec3 z = cross(x, y);
  EXPECT_DOUBLE_EQ(z[2], 1);
  EXPECT_DOUBLE_EQ(outer(x, y)[0][1], 1);
  EXPECT_DOUBLE_EQ(outer(x, y)[1][0], 0);
}

TEST(Observables, SimpleShearReducesToComponentForms) {
  const double g = 0.037;
  Mat3 L{};
  L[0][1] = g;  // dv_x/dy = g
  const RateDecomposition r = decompose(L);
  EXPECT_NEAR(r.g, g, 1e-15);
  EXPECT_NEAR(r.gdot, g / 2, 1e-15);
  EXPECT_NEAR(r.D[0][1], g / 2, 1e-15);
  EXPECT_NEAR(r.W[0][1], g / 2, 1e-15);
  EXPECT_NEAR(r.W[1][0], -g / 2, 1e-15);

  const Mat3 s = sample_stress();
  const double P = -trace(s) / 3;
  const double dbar = 1.0, rho_p = 1.91;
  const FlowObservables o = flow_observables(s, r, dbar, rho_p);
  EXPECT_NEAR(o.pressure, 31.0 / 30.0, 1e-15);
  EXPECT_NEAR(o.mu, s[0][1] / P, 1e-12);
  EXPECT_NEAR(o.N1_P, (s[1][1] - s[0][0]) / P, 1e-12);
  EXPECT_NEAR(o.N0_P, (2 * s[2][2] - s[0][0] - s[1][1]) / (2 * P), 1e-12);
  EXPECT_NEAR(o.beta, 1, 1e-12);
  EXPECT_NEAR(o.I, g * dbar * std::sqrt(rho_p / P), 1e-15);
  EXPECT_NEAR(o.I_paper, o.I / 4, 1e-15);
  EXPECT_GT(o.mu, 0);  // positive shear stress with positive shear rate
}

TEST(Observables, ReversedSimpleShearGivesBetaMinusOneAndSameMagnitudes) {
  const double g = 0.5;
  Mat3 L{};
  L[0][1] = -g;
  const Mat3 s = sample_stress();
  const double P = -trace(s) / 3;
  const FlowObservables o = flow_observables(s, decompose(L), 1.0, 1.91);
  EXPECT_NEAR(o.beta, -1, 1e-12);
  EXPECT_NEAR(o.mu, -s[0][1] / P, 1e-12);
  EXPECT_NEAR(o.N1_P, (s[1][1] - s[0][0]) / P, 1e-12);  // even in the shear rate
}

TEST(Observables, SimpleShearInARotatedFrameKeepsObservables) {
  // Same physical flow and stress seen in a rotated frame: the tensorial forms are invariant,
  // |beta| stays 1 (the sign convention is tied to lab axes).
  const double g = 0.2;
  Mat3 L{};
  L[0][1] = g;
  const Mat3 s = sample_stress();
  const FlowObservables ref = flow_observables(s, decompose(L), 1.0, 1.91);
  const Mat3 R = rotation({0.3, -0.5, 0.8}, 0.7);
  const FlowObservables rot = flow_observables(rotate(R, s), decompose(rotate(R, L)), 1.0, 1.91);
  EXPECT_NEAR(rot.mu, ref.mu, 1e-12);
  EXPECT_NEAR(rot.N1_P, ref.N1_P, 1e-12);
  EXPECT_NEAR(rot.N0_P, ref.N0_P, 1e-12);
  EXPECT_NEAR(std::abs(rot.beta), 1, 1e-12);
  EXPECT_NEAR(rot.pressure, ref.pressure, 1e-12);
  EXPECT_NEAR(rot.I, ref.I, 1e-12);
}

TEST(Observables, PlanarExtensionGivesBetaZero) {
  const double e = 0.01;
  const Mat3 L{{{e, 0, 0}, {0, -e, 0}, {0, 0, 0}}};
  const RateDecomposition r = decompose(L);
  EXPECT_NEAR(r.g, 2 * e, 1e-15);  // 2 D:D = 4 e^2
  const FlowObservables o = flow_observables(sample_stress(), r, 1.0, 1.91);
  EXPECT_NEAR(o.beta, 0, 1e-12);
  // Extension along the diagonal (symmetric L): still no vorticity.
  const Mat3 L45{{{0, e, 0}, {e, 0, 0}, {0, 0, 0}}};
  EXPECT_NEAR(flow_observables(sample_stress(), decompose(L45), 1.0, 1.91).beta, 0, 1e-12);
}

TEST(Observables, MixedFlowBetaInterpolates) {
  // L = g [[0, 1], [lambda, 0]]: beta = (1 - lambda) / (1 + lambda).
  const double g = 0.3, lambda = 0.25;
  Mat3 L{};
  L[0][1] = g;
  L[1][0] = lambda * g;
  const FlowObservables o = flow_observables(sample_stress(), decompose(L), 1.0, 1.91);
  EXPECT_NEAR(o.beta, (1 - lambda) / (1 + lambda), 1e-12);
}

TEST(Observables, ZeroRateOrPressureGivesNaNNotInf) {
  const Mat3 s = sample_stress();
  const FlowObservables o = flow_observables(s, decompose(zero3()), 1.0, 1.91);
  EXPECT_TRUE(std::isnan(o.mu));
  EXPECT_TRUE(std::isnan(o.N1_P));
  EXPECT_TRUE(std::isnan(o.N0_P));
  EXPECT_TRUE(std::isnan(o.beta));
  EXPECT_DOUBLE_EQ(o.I, 0);
  EXPECT_DOUBLE_EQ(o.I_paper, 0);
  EXPECT_GT(o.pressure, 0);

  Mat3 L{};
  L[0][1] = 0.1;
  const FlowObservables empty = flow_observables(zero3(), decompose(L), 1.0, 1.91);
  EXPECT_DOUBLE_EQ(empty.pressure, 0);
  EXPECT_TRUE(std::isnan(empty.mu));
  EXPECT_TRUE(std::isnan(empty.I));
  EXPECT_TRUE(std::isnan(empty.I_paper));
}

TEST(Observables, StressFromLammpsPressureIsTensionPositive) {
  // LAMMPS reports compressive pressure positive; a sheared packing under P = 1e-3 with
  // tau = 0.3 P has pxy = -tau in LAMMPS' sign.
  const Mat3 s = stress_from_lammps_pressure(1e-3, 1e-3, 1e-3, -3e-4, 0, 0);
  Mat3 L{};
  L[0][1] = 1e-4;
  const FlowObservables o = flow_observables(s, decompose(L), 1.0, 1.91);
  EXPECT_NEAR(o.pressure, 1e-3, 1e-18);
  EXPECT_NEAR(o.mu, 0.3, 1e-12);
  EXPECT_NEAR(o.N1_P, 0, 1e-12);
  EXPECT_NEAR(o.N0_P, 0, 1e-12);
}

TEST(Observables, InertialNumberFormulas) {
  Mat3 L{};
  L[0][1] = 2e-3;
  const Mat3 s = stress_from_lammps_pressure(1e-4, 1e-4, 1e-4, 0, 0, 0);
  const FlowObservables o = flow_observables(s, decompose(L), 1.02, 1.91);
  EXPECT_NEAR(o.I, 2e-3 * 1.02 * std::sqrt(1.91 / 1e-4), 1e-14);
  EXPECT_NEAR(o.I_paper, 1e-3 * 0.51 * std::sqrt(1.91 / 1e-4), 1e-14);
}

TEST(Observables, UnwrapWithoutFlipIsIdentity) {
  const Cell prev{10, 11, 12, 1.5, -2, 0.5};
  const Cell cur{10.1, 11, 12, 1.7, -2.1, 0.4};
  const Cell u = unwrap_cell(prev, cur);
  EXPECT_DOUBLE_EQ(u.xy, cur.xy);
  EXPECT_DOUBLE_EQ(u.xz, cur.xz);
  EXPECT_DOUBLE_EQ(u.yz, cur.yz);
  EXPECT_DOUBLE_EQ(u.lx, cur.lx);
  EXPECT_THROW(unwrap_cell(prev, Cell{}), std::invalid_argument);
}

TEST(Observables, ConstantShearThroughManyFlipsGivesConstantRate) {
  // True flow L (strictly upper triangular keeps the box restricted triclinic); the true cell
  // is h(t) = exp(L t) h0 = (I + L t + (L t)^2 / 2) h0. LAMMPS hands us flipped cells.
  const double gxy = 0.011, gxz = -0.004, gyz = 0.007, dt = 3.0;
  const Mat3 L{{{0, gxy, gxz}, {0, 0, gyz}, {0, 0, 0}}};
  const Mat3 h0 = box_matrix(Cell{10, 9, 11, 0, 0, 0});
  auto true_cell = [&](double t) {
    const Mat3 Lt = scale(L, t);
    const Mat3 E = add(add(identity3(), Lt), scale(matmul(Lt, Lt), 0.5));
    return cell_from_matrix(matmul(E, h0));
  };
  int flips = 0, xy_flips = 0, yz_flips = 0;
  std::array<long, 3> previous_offsets{0, 0, 0};
  Cell previous_wrapped = true_cell(0);
  Cell previous_unwrapped = previous_wrapped;
  for (int step = 1; step <= 200; ++step) {
    const Cell truth = true_cell(step * dt);
    const Cell wrapped = lammps_flip(truth);
    // A flip happened iff the integer lattice offsets between true and wrapped cell changed.
    const auto offsets = lattice_offsets(truth, wrapped);
    const bool flipped = offsets != previous_offsets;
    if (flipped) {
      ++flips;
      // Without unwrapping a flip looks like an enormous strain rate.
      const Mat3 raw = velocity_gradient(previous_wrapped, wrapped, dt);
      double worst = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(raw[i][j] - L[i][j]));
      EXPECT_GT(worst, 0.05) << "step " << step;
    }
    if (offsets[0] != previous_offsets[0]) ++xy_flips;
    if (offsets[1] != previous_offsets[1]) ++yz_flips;
    previous_offsets = offsets;
    const Cell unwrapped = unwrap_cell(previous_unwrapped, wrapped);
    EXPECT_NEAR(unwrapped.xy, truth.xy, 1e-9) << "step " << step;
    EXPECT_NEAR(unwrapped.xz, truth.xz, 1e-9) << "step " << step;
    EXPECT_NEAR(unwrapped.yz, truth.yz, 1e-9) << "step " << step;
    const Mat3 rate = velocity_gradient(previous_unwrapped, unwrapped, dt);
    expect_mat_near(rate, L, 1e-12);
    previous_unwrapped = unwrapped;
    previous_wrapped = wrapped;
  }
  // Shear strain 200*3*0.011 = 6.6 in xy and 4.2 in yz: several flips of each kind.
  EXPECT_GE(xy_flips, 5);
  EXPECT_GE(yz_flips, 4);
  EXPECT_GE(flips, xy_flips);
}

TEST(Observables, VelocityGradientRejectsBadInterval) {
  const Cell c{1, 1, 1, 0, 0, 0};
  EXPECT_THROW(velocity_gradient(c, c, 0), std::invalid_argument);
  EXPECT_THROW(velocity_gradient(c, c, -1), std::invalid_argument);
  EXPECT_THROW(velocity_gradient(c, c, std::nan("")), std::invalid_argument);
  expect_mat_near(velocity_gradient(c, c, 1), zero3(), 0);
}

TEST(Observables, VelocityGradientOfExpandingBox) {
  // lx grows at constant relative rate: L_xx = ln(l1/l0)/dt approximately, exactly
  // (l1 - l0) / (dt (l0 + l1)/2) by the midpoint rule.
  const Cell a{10, 10, 10, 0, 0, 0}, b{10.2, 10, 9.9, 0, 0, 0};
  const Mat3 L = velocity_gradient(a, b, 2);
  EXPECT_NEAR(L[0][0], 0.2 / (2 * 10.1), 1e-15);
  EXPECT_NEAR(L[2][2], -0.1 / (2 * 9.95), 1e-15);
  EXPECT_NEAR(L[1][1], 0, 1e-15);
}

TEST(Observables, MinCellHeightOfTiltedBox) {
  EXPECT_NEAR(min_cell_height(Cell{10, 12, 14, 0, 0, 0}), 10, 1e-12);
  // xy = 5 tilts b; the faces spanned by b and c are lx ly / sqrt(ly^2 + xy^2) apart.
  EXPECT_NEAR(min_cell_height(Cell{10, 10, 10, 5, 0, 0}), 100 / std::sqrt(125.0), 1e-12);
  // A thin vorticity length dominates.
  EXPECT_NEAR(min_cell_height(Cell{10, 10, 0.8, 4, 3, -2}), 0.8, 1e-12);
  // General tilt: compare with V / |b x c| etc. computed by hand.
  const Cell c{8, 9, 10, 3, 2, -4};
  const Vec3 a{8, 0, 0}, b{3, 9, 0}, cc{2, -4, 10};
  const double V = 720;
  const double expected =
      std::min({V / norm(cross(b, cc)), V / norm(cross(cc, a)), V / norm(cross(a, b))});
  EXPECT_NEAR(min_cell_height(c), expected, 1e-12);
  EXPECT_LT(min_cell_height(c), 8);
}

TEST(Observables, FabricAnisotropy) {
  EXPECT_NEAR(fabric_anisotropy(zero3()), 0, 1e-15);
  EXPECT_NEAR(fabric_anisotropy(scale(identity3(), 1.0 / 3)), 0, 1e-15);  // isotropic <nn>
  // Uniaxial deviator c diag(2, -1, -1): a:a = 6 c^2, a_c = 3 c.
  const double c = 0.04;
  EXPECT_NEAR(fabric_anisotropy(Mat3{{{2 * c, 0, 0}, {0, -c, 0}, {0, 0, -c}}}), 3 * c, 1e-15);
  // Pure shear fabric a_xy = a_yx = s: a:a = 2 s^2, a_c = sqrt(3) s.
  const double s = 0.1;
  EXPECT_NEAR(fabric_anisotropy(Mat3{{{0, s, 0}, {s, 0, 0}, {0, 0, 0}}}), std::sqrt(3.0) * s,
              1e-15);
}

TEST(Observables, VolumeFraction) {
  // One sphere of diameter 1 in a unit cube.
  EXPECT_NEAR(volume_fraction(1.0, 1.0), std::numbers::pi / 6, 1e-15);
  EXPECT_NEAR(volume_fraction(1000 * 1.0, 1000 * std::numbers::pi / 6 / 0.6), 0.6, 1e-12);
}

TEST(Observables, SymmetricEigenOfRotatedDiagonal) {
  const Mat3 R = rotation({1, 2, 3}, 1.1);
  const Mat3 m = rotate(R, Mat3{{{1, 0, 0}, {0, -2, 0}, {0, 0, 3}}});
  const Eigen3 e = symmetric_eigen(m);
  EXPECT_NEAR(e.values[0], 3, 1e-13);
  EXPECT_NEAR(e.values[1], 1, 1e-13);
  EXPECT_NEAR(e.values[2], -2, 1e-13);
  for (int i = 0; i < 3; ++i) {
    const Vec3& v = e.vectors[i];
    Vec3 mv{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mv[r] += m[r][c] * v[c];
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(mv[r], e.values[i] * v[r], 1e-13);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(dot(v, e.vectors[k]), i == k ? 1 : 0, 1e-13);
  }
}

TEST(Observables, SymmetricEigenDegenerateAndDiagonalCases) {
  const Eigen3 id = symmetric_eigen(identity3());
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(id.values[i], 1);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(dot(id.vectors[i], id.vectors[k]), i == k, 1e-15);
  }
  const Eigen3 d = symmetric_eigen(Mat3{{{-1, 0, 0}, {0, 5, 0}, {0, 0, 2}}});
  EXPECT_DOUBLE_EQ(d.values[0], 5);
  EXPECT_DOUBLE_EQ(d.values[1], 2);
  EXPECT_DOUBLE_EQ(d.values[2], -1);
  EXPECT_NEAR(std::abs(d.vectors[0][1]), 1, 1e-15);
  // Two equal eigenvalues, tiny scale (an almost arrested D).
  const Mat3 R = rotation({0, 1, 1}, 0.4);
  const Mat3 m = rotate(R, Mat3{{{1e-9, 0, 0}, {0, 1e-9, 0}, {0, 0, -2e-9}}});
  const Eigen3 e = symmetric_eigen(m);
  EXPECT_NEAR(e.values[0], 1e-9, 1e-22);
  EXPECT_NEAR(e.values[1], 1e-9, 1e-22);
  EXPECT_NEAR(e.values[2], -2e-9, 1e-22);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(dot(e.vectors[i], e.vectors[k]), i == k, 1e-13);
}

TEST(Observables, UnwrapFollowsABoxThatAlsoChangesShape) {
  // Lengths breathe and shrink (as lz does under stress control) while all three tilts grow
  // through flips; unwrapping must recover the flip-free tilts at every sample.
  auto truth_at = [](double t) {
    return Cell{10 + 0.5 * std::sin(0.01 * t), 9 * (1 + 0.002 * t),
                11 * std::exp(-0.001 * t),     0.2 * t,
                -0.05 * t + 0.0004 * t * t,    0.15 * t};
  };
  Cell previous_unwrapped = truth_at(0);
  Mat3 previous_rate{};
  for (int step = 1; step <= 400; ++step) {
    const double t = step * 1.0;
    const Cell truth = truth_at(t);
    const Cell unwrapped = unwrap_cell(previous_unwrapped, lammps_flip(truth));
    ASSERT_NEAR(unwrapped.xy, truth.xy, 1e-9) << "step " << step;
    ASSERT_NEAR(unwrapped.xz, truth.xz, 1e-9) << "step " << step;
    ASSERT_NEAR(unwrapped.yz, truth.yz, 1e-9) << "step " << step;
    EXPECT_DOUBLE_EQ(cell_volume(unwrapped), cell_volume(truth));
    // A smooth deformation gives a smoothly varying rate, never a jump.
    const Mat3 rate = velocity_gradient(previous_unwrapped, unwrapped, 1.0);
    if (step > 1) expect_mat_near(rate, previous_rate, 2e-3);
    previous_rate = rate;
    previous_unwrapped = unwrapped;
  }
}

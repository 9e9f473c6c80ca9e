#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hyservo/core/trajectory.hpp"
#include "trajectory_checks.hpp"

using namespace hyservo;

namespace {

// Each analytic derivative against a 4th-order central difference of the one below it.
void expect_derivatives_match(const Trajectory& tr, double t, double tol_rel) {
  test::expect_derivatives_match(tr, t, tol_rel, 1e-4, 1e-3);
}

}  // namespace

TEST(SineRamp, DerivativesMatchCentralDifferences) {
  const Trajectory tr = SineRampTrajectory{};
  for (double t = 0.05; t < 20.0; t += 0.37) expect_derivatives_match(tr, t, 1e-6);
}

TEST(SineRamp, PaperCase1Peaks) {
  // docs/consistent-benchmark.md: |ẋ1d| ≈ 0.0617 m/s, |ẍ1d| ≈ 0.193 m/s², |x⃛1d| ≈ 0.609 m/s³ over
  // 0–20 s.
  const Trajectory tr = SineRampTrajectory{};
  double v = 0, a = 0, j = 0;
  for (long k = 0; k <= 100000; ++k) {
    const ReferenceSample r = evaluate(tr, k * 2e-4);
    v = std::max(v, std::fabs(r.v_m_per_s));
    a = std::max(a, std::fabs(r.a_m_per_s2));
    j = std::max(j, std::fabs(r.j_m_per_s3));
  }
  EXPECT_NEAR(v, 0.0617, 0.0005);
  EXPECT_NEAR(a, 0.193, 0.001);
  EXPECT_NEAR(j, 0.609, 0.002);
  // Starts at rest, as the plant does.
  const ReferenceSample r0 = evaluate(tr, 0.0);
  EXPECT_EQ(r0.x_m, 0.0);
  EXPECT_EQ(r0.v_m_per_s, 0.0);
}

TEST(PointToPoint, DerivativesMatchCentralDifferences) {
  const Trajectory tr = PointToPointTrajectory{};
  for (double t = 0.013; t < 20.0; t += 0.173) expect_derivatives_match(tr, t, 1e-5);
}

TEST(PointToPoint, RestToRestWithContinuousJerk) {
  const PointToPointTrajectory p{};
  // At rest at the segment boundaries, at the right level; every derivative continuous there.
  for (double t : {0.0, 2.0, 5.0, 7.0, 10.0, 12.0, 15.0, 17.0}) {
    const ReferenceSample before = p.evaluate(t - 1e-9), after = p.evaluate(t + 1e-9);
    EXPECT_NEAR(before.x_m, after.x_m, 1e-12) << t;
    EXPECT_NEAR(after.v_m_per_s, 0.0, 1e-9) << t;
    EXPECT_NEAR(after.a_m_per_s2, 0.0, 1e-6) << t;
    EXPECT_NEAR(before.j_m_per_s3, after.j_m_per_s3, 1e-5) << t;
  }
  EXPECT_NEAR(p.evaluate(3.0).x_m, 0.020, 1e-15);
  EXPECT_NEAR(p.evaluate(8.0).x_m, 0.0, 1e-15);
  EXPECT_NEAR(p.evaluate(1.0).x_m, 0.010, 1e-15);  // s(1/2) = 1/2 by symmetry
  // Peak velocity of the degree-7 smoothstep: s'(1/2) = 35/16, so 20 mm · 35/16 / 2 s.
  EXPECT_NEAR(p.evaluate(1.0).v_m_per_s, 0.020 * 35.0 / 16.0 / 2.0, 1e-12);
}

TEST(Sine, DerivativesMatchCentralDifferences) {
  const Trajectory tr = SineTrajectory{0.01, 3.0, 0.4, 0.002};
  for (double t = 0.0; t < 5.0; t += 0.31) expect_derivatives_match(tr, t, 1e-6);
}

TEST(Constant, HasNoDerivatives) {
  const ReferenceSample r = evaluate(Trajectory{ConstantTrajectory{0.005}}, 3.0);
  EXPECT_EQ(r.x_m, 0.005);
  EXPECT_EQ(r.v_m_per_s, 0.0);
  EXPECT_EQ(r.j_m_per_s3, 0.0);
}

TEST(Smoothstep7, EndpointsAndSymmetry) {
  EXPECT_EQ(smoothstep7(0.0).s, 0.0);
  EXPECT_EQ(smoothstep7(1.0).s, 1.0);
  for (double t = 0.0; t <= 1.0; t += 0.05) {
    EXPECT_NEAR(smoothstep7(t).s + smoothstep7(1.0 - t).s, 1.0, 1e-12);
  }
}

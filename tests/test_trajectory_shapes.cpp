// The set-point, test-signal and sampled references (trajectory.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "hyservo/core/trajectory.hpp"
#include "trajectory_checks.hpp"

using namespace hyservo;

namespace {

// Each derivative against a 4th-order central difference of the one below it, where the
// reference is smooth around t.
void expect_consistent(const Trajectory& tr, double t, double tol_rel) {
  test::expect_derivatives_match(tr, t, tol_rel, 1e-5, 1e-6);
}

}  // namespace

TEST(StepTrajectory, MovesFromInitialToFinalWithContinuousJerk) {
  const StepTrajectory s{0.001, 0.006, 0.5, 0.1};
  EXPECT_EQ(s.evaluate(0.2), (ReferenceSample{0.001, 0.0, 0.0, 0.0}));
  EXPECT_EQ(s.evaluate(0.7), (ReferenceSample{0.006, 0.0, 0.0, 0.0}));
  EXPECT_NEAR(s.evaluate(0.55).x_m, 0.0035, 1e-15);  // halfway: the smoothstep is symmetric
  for (double t = 0.505; t < 0.6; t += 0.01) expect_consistent(s, t, 1e-5);
  // The jerk is continuous at the edge's ends: zero on both sides.
  EXPECT_NEAR(s.evaluate(0.5 + 1e-12).j_m_per_s3, 0.0, 1e-6);
  EXPECT_NEAR(s.evaluate(0.6 - 1e-12).j_m_per_s3, 0.0, 1e-6);
}

TEST(SquareTrajectory, AlternatesBetweenLowAndHighEachHalfPeriod) {
  const SquareTrajectory s{-0.002, 0.004, 2.0, 0.2};
  EXPECT_DOUBLE_EQ(s.evaluate(0.5).x_m, 0.004);
  EXPECT_DOUBLE_EQ(s.evaluate(1.5).x_m, -0.002);
  EXPECT_DOUBLE_EQ(s.evaluate(2.5).x_m, 0.004);    // periodic
  EXPECT_NEAR(s.evaluate(1.1).x_m, 0.001, 1e-15);  // mid-edge
  for (double t : {0.05, 0.15, 1.03, 1.17, 2.09}) expect_consistent(s, t, 1e-5);
}

TEST(ChirpTrajectory, FrequencySweepsAsDeclared) {
  for (const bool log : {false, true}) {
    const ChirpTrajectory c{0.002, 0.001, 0.5, 8.0, 4.0, log};
    EXPECT_DOUBLE_EQ(c.evaluate(0.0).x_m, 0.001);
    for (double t = 0.1; t < 3.95; t += 0.29) expect_consistent(c, t, 2e-5);
    for (double t = 4.1; t < 6.0; t += 0.37) expect_consistent(c, t, 2e-5);  // at f1 beyond T
  }
  // The instantaneous frequency from the phase rate: f(t) = f0 + (f1 - f0) t / T (linear),
  // f0 (f1/f0)^(t/T) (logarithmic), read off at a zero of sin φ where ẋ1d = a φ' cos φ = ±a φ'.
  const ChirpTrajectory lin{1.0, 0.0, 1.0, 3.0, 2.0, false};
  const ChirpTrajectory lg{1.0, 0.0, 1.0, 4.0, 2.0, true};
  // φ(t) of the linear chirp = 2π (t + t²/2): φ(1) = 3π, a zero of sin.
  EXPECT_NEAR(std::fabs(lin.evaluate(1.0).v_m_per_s), 2.0 * M_PI * 2.0, 1e-9);
  // Logarithmic: f(t) = 2^t, φ(t) = 2π (2^t − 1)/ln 2; at t with 2^t = 1 + ln 2 · k/2 sin φ = 0.
  const double t = std::log2(1.0 + std::log(2.0) / 2.0 * 4.0);
  EXPECT_NEAR(std::fabs(lg.evaluate(t).v_m_per_s), 2.0 * M_PI * std::exp2(t), 1e-9);
}

TEST(MultisineTrajectory, IsTheSumOfItsSines) {
  const MultisineTrajectory m{0.001, {0.002, 0.0005}, {1.0, 7.0}, {0.3, -1.2}};
  for (double t : {0.0, 0.13, 0.77, 2.4}) {
    const double x =
        0.001 + 0.002 * std::sin(2 * M_PI * t + 0.3) + 0.0005 * std::sin(2 * M_PI * 7.0 * t - 1.2);
    EXPECT_NEAR(m.evaluate(t).x_m, x, 1e-15);
    expect_consistent(m, t + 0.01, 2e-5);
  }
}

// Samples of a polynomial of degree 7 with its exact derivatives are interpolated exactly.
TEST(SampledTrajectory, ReproducesADegreeSevenPolynomial) {
  auto p = [](double t) {
    return ReferenceSample{1e-3 * (1 + t - 2 * t * t + 0.5 * std::pow(t, 5) - 0.1 * std::pow(t, 7)),
                           1e-3 * (1 - 4 * t + 2.5 * std::pow(t, 4) - 0.7 * std::pow(t, 6)),
                           1e-3 * (-4 + 10 * std::pow(t, 3) - 4.2 * std::pow(t, 5)),
                           1e-3 * (30 * t * t - 21 * std::pow(t, 4))};
  };
  const double step = 0.25;
  std::vector<ReferenceSample> samples;
  for (int i = 0; i <= 8; ++i) samples.push_back(p(i * step));
  const SampledTrajectory s(step, samples);
  for (double t = 0.0; t < 2.0; t += 0.0371) {
    const ReferenceSample a = s.evaluate(t), b = p(t);
    EXPECT_NEAR(a.x_m, b.x_m, 1e-15) << t;
    EXPECT_NEAR(a.v_m_per_s, b.v_m_per_s, 1e-14) << t;
    EXPECT_NEAR(a.a_m_per_s2, b.a_m_per_s2, 1e-13) << t;
    EXPECT_NEAR(a.j_m_per_s3, b.j_m_per_s3, 1e-12) << t;
  }
  // After the last sample: its position, at rest.
  EXPECT_EQ(s.evaluate(5.0), (ReferenceSample{p(2.0).x_m, 0.0, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(s.end_s(), 2.0);
}

TEST(SampledTrajectory, RefusesTooFewSamplesABadStepOrNonFiniteValues) {
  EXPECT_THROW(SampledTrajectory(0.1, {ReferenceSample{}}), std::invalid_argument);
  EXPECT_THROW(SampledTrajectory(0.0, {ReferenceSample{}, ReferenceSample{}}),
               std::invalid_argument);
  EXPECT_THROW(SampledTrajectory(0.1, {ReferenceSample{}, ReferenceSample{NAN, 0, 0, 0}}),
               std::invalid_argument);
}

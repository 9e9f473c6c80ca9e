// ARC: its projection, convergence, behaviour under noise and robust term, each on the design model
// (7) integrated here on its own (design_model_loop.hpp), so that the true θ and the true lumped
// disturbance are known exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "design_model_loop.hpp"
#include "hyservo/hyservo.hpp"

using namespace hyservo;
using namespace hyservo::test;

namespace {

ArcDesign two_sine_design(const ArcGains& g, double d_max) {
  ArcDesign d;
  d.low = {kNominal.theta1 / 2, kNominal.theta2 / 2, kNominal.theta3 / 2, -d_max};
  d.high = {kNominal.theta1 * 2, kNominal.theta2 * 2, kNominal.theta3 * 2, d_max};
  std::array<double, 4> ms{0.0, 0.0, 0.0, 1.0};
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const ReferenceSample r = two_sines(2.0 * M_PI * i / n);  // one period of both sines
    ms[0] += r.j_m_per_s3 * r.j_m_per_s3 / n;
    ms[1] += r.v_m_per_s * r.v_m_per_s / n;
    ms[2] += r.a_m_per_s2 * r.a_m_per_s2 / n;
  }
  for (int i = 0; i < 4; ++i) {
    d.adaptation_gain[i] = g.adaptation_rate_per_s * kNominal.theta1 * g.k3 / ms[i];
  }
  return d;
}

ArcGains arc_gains() {
  ArcGains g;
  g.k1 = 97.455;
  g.k2 = g.k3 = 995.97;
  g.adaptation_rate_per_s = 2.0;
  g.disturbance_bound_V = 0.05;
  return g;
}

}  // namespace

// ARC: whatever the input (huge, wild, one-signed), the estimates never leave the box.
TEST(Arc, EstimatesStayInTheProjectionBoxUnderAnyInput) {
  const ArcGains g = arc_gains();
  const ArcDesign d = two_sine_design(g, 0.05);
  ArcController c(kNominal, g, d, kPeriod);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> wild(-1e3, 1e3);
  bool touched_low = false, touched_high = false;
  for (int k = 0; k < 200000; ++k) {
    const double scale = k < 100000 ? 1.0 : 1e6;  // then a second phase far outside the task
    Measurement y{scale * wild(rng), scale * wild(rng), scale * wild(rng)};
    const ReferenceSample r{wild(rng), wild(rng), wild(rng), wild(rng)};
    ASSERT_TRUE(std::isfinite(c.step(y, r)));
    for (int i = 0; i < 4; ++i) {
      ASSERT_GE(c.estimates()[i], d.low[i]) << "estimate " << i << " at step " << k;
      ASSERT_LE(c.estimates()[i], d.high[i]) << "estimate " << i << " at step " << k;
      touched_low |= c.estimates()[i] == d.low[i];
      touched_high |= c.estimates()[i] == d.high[i];
    }
  }
  EXPECT_TRUE(touched_low && touched_high) << "the projection was never active: a weak test";
}

// ARC on a persistently exciting run of the design model without disturbance: the estimates
// converge to the true θ (here 30 % off the nominal in each component) and d̂ to 0.
TEST(Arc, EstimatesConvergeToTheTrueThetaOnAPersistentlyExcitingRun) {
  const ArcGains g = arc_gains();
  ArcController c(kNominal, g, two_sine_design(g, 0.05), kPeriod);
  DesignModelLoop loop;
  loop.theta = {1.3 * kNominal.theta1, 0.7 * kNominal.theta2, 1.3 * kNominal.theta3};
  loop.reference = two_sines;
  loop.x = {0.0, two_sines(0).v_m_per_s, two_sines(0).a_m_per_s2};
  c.reset();
  // The zero-order hold delays the input by T/2 on average, which the estimates absorb: they
  // converge to the sampled-data plant's θ1 + θ3 T/2, θ2, θ3 + θ2 T/2 (docs/controllers.md).
  const Theta& th = loop.theta;
  const double true_theta[3] = {th.theta1 + th.theta3 * kPeriod / 2, th.theta2,
                                th.theta3 + th.theta2 * kPeriod / 2};
  std::array<double, 4> at_5s{};
  for (int k = 0; k < 60.0 / kPeriod; ++k) {
    loop.period(c);
    if (k == static_cast<int>(5.0 / kPeriod)) at_5s = c.estimates();
  }
  for (int i = 0; i < 3; ++i) {
    const double error = std::abs(c.estimates()[i] - true_theta[i]) / true_theta[i];
    EXPECT_LT(error, 0.01) << "theta" << i + 1 << " estimate " << c.estimates()[i] << " vs "
                           << true_theta[i];
    EXPECT_LT(error, std::abs(at_5s[i] - true_theta[i]) / true_theta[i] + 1e-12)
        << "theta" << i + 1 << " does not converge";
  }
  EXPECT_LT(std::abs(c.estimates()[3]), 1e-3 * g.disturbance_bound_V);
}

// ARC under zero-mean sensor noise (robust-case1's [sensors]): the desired-compensation
// regressor φd carries no noise and the loop is linear, so noise adds a zero-mean fluctuation
// to the estimates and no bias (a regressor built from the measured x2, x3 would drift: their
// noise times z3's has a non-zero mean). The mean of θ̂2 and d̂ over the last 40 s of a noisy
// run is the noise-free run's final estimate. θ̂1 and θ̂3 carry less of u than the noise does
// (θ1 x⃛1d ≈ 1e-6 V against ≈ 2e-3 V of noise in θ1n k3 z3): they wander inside the box, which
// is what the projection is for (docs/controllers.md); every estimate stays in the box.
TEST(Arc, NoParameterDriftUnderSensorNoise) {
  const ArcGains g = arc_gains();
  const ArcDesign design = two_sine_design(g, 0.05);
  std::array<double, 4> clean{}, mean{};
  for (const bool noisy : {false, true}) {
    ArcController c(kNominal, g, design, kPeriod);
    DesignModelLoop loop;
    loop.reference = two_sines;
    loop.x = {0.0, two_sines(0).v_m_per_s, two_sines(0).a_m_per_s2};
    std::mt19937_64 rng(11);
    std::normal_distribution<double> n2(0.0, 1e-3), n3(0.0, 0.5);
    if (noisy) {
      loop.sensor = [&](Measurement& y) {
        y.x2_m_per_s += n2(rng);
        y.x3_m_per_s2 += n3(rng);
      };
    }
    const int periods = static_cast<int>(60.0 / kPeriod), from = static_cast<int>(20.0 / kPeriod);
    for (int k = 0; k < periods; ++k) {
      loop.period(c);
      for (int i = 0; i < 4; ++i) {
        ASSERT_TRUE(design.low[i] <= c.estimates()[i] && c.estimates()[i] <= design.high[i]);
        if (noisy && k >= from) mean[i] += c.estimates()[i] / (periods - from);
      }
    }
    if (!noisy) clean = c.estimates();
  }
  for (int i = 0; i < 4; ++i) {
    const double width = design.high[i] - design.low[i];
    std::printf("estimate %d: clean %.6g, noisy mean %.6g, difference %.3g of the box\n", i + 1,
                clean[i], mean[i], (mean[i] - clean[i]) / width);
    if (i == 1 || i == 3) {
      EXPECT_LT(std::abs(mean[i] - clean[i]), 1e-3 * width) << "estimate " << i + 1 << " drifts";
    }
  }
}

// ARC's nonlinear robust term u_s2 = -h^2 z3 / (4 epsilon) on a run of the design model with
// theta 30 % off the nominal and a lumped disturbance within d_max: at every period Yao's two
// conditions hold with the true model error e = phi_d^T (estimate - (theta, 0)) + Delta(t):
// z3 u_s2 <= 0 and z3 (u_s2 + e) <= epsilon, and |e| <= h. Without it (epsilon = 0) the
// controller has only the four estimates as internals.
TEST(Arc, TheNonlinearRobustTermMeetsItsConditionsOnARun) {
  ArcGains g = arc_gains();
  g.precision_V_m_per_s2 = 0.5;
  ArcController c(kNominal, g, two_sine_design(g, 0.05), kPeriod);
  ASSERT_EQ(c.internal_names().size(), 7u);
  DesignModelLoop loop;
  loop.theta = {1.3 * kNominal.theta1, 0.7 * kNominal.theta2, 1.3 * kNominal.theta3};
  loop.delta_V = [](double t) { return 0.03 * std::sin(3.0 * t) + 0.01; };
  loop.reference = two_sines;
  const Theta& th = loop.theta;
  double closest = -1e300;  // the largest z3 (u_s2 + e) / epsilon met: how tight the bound is
  for (int k = 0; k < 10.0 / kPeriod; ++k) {
    const double t = loop.t;
    const ReferenceSample r = loop.reference(t);
    loop.period(c);
    const double z3 = c.internal(4), h = c.internal(5), u_s2 = c.internal(6);
    const std::array<double, 4>& e_hat = c.estimates();
    const double e = r.j_m_per_s3 * (e_hat[0] - th.theta1) + r.v_m_per_s * (e_hat[1] - th.theta2) +
                     r.a_m_per_s2 * (e_hat[2] - th.theta3) - e_hat[3] + loop.delta_V(t);
    ASSERT_LE(z3 * u_s2, 0.0) << "at t = " << t;
    ASSERT_LE(std::fabs(e), h) << "at t = " << t;
    ASSERT_LE(z3 * (u_s2 + e), g.precision_V_m_per_s2 * (1.0 + 1e-12)) << "at t = " << t;
    closest = std::max(closest, z3 * (u_s2 + e) / g.precision_V_m_per_s2);
  }
  std::printf("largest z3 (u_s2 + e) / epsilon on the run: %.3g\n", closest);
  EXPECT_GT(closest, 0.0) << "the model error never pushed against u_s2: a weak test";
  g.precision_V_m_per_s2 = 0.0;
  const ArcController without(kNominal, g, two_sine_design(g, 0.05), kPeriod);
  EXPECT_EQ(without.internal_names().size(), 4u);
}

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "malloc_counter.hpp"
#include "paper_gains.hpp"

using namespace hyservo;

namespace {

const Theta kTheta{0.0803, 7.97e4, 36.1};

// A measurement whose unfiltered z3 (ż2 + k2 z2) equals e for the zero reference:
// z1 = ż1 = 0, z̈1 = x3 = e.
Measurement with_unfiltered_z3(double e) {
  return Measurement{0.0, 0.0, e};
}

double sign(double x) {
  return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
}

}  // namespace

static_assert(noexcept(std::declval<SriseController&>().step(Measurement{}, ReferenceSample{})));
static_assert(noexcept(std::declval<RiseController&>().step(Measurement{}, ReferenceSample{})));
static_assert(noexcept(std::declval<PidController&>().step(Measurement{}, ReferenceSample{})));
static_assert(noexcept(std::declval<Controller&>().reset()));

TEST(Feedforward, CorrectedFormOfTwelve) {
  // u_a = θ1 x⃛1d + θ2 ẋ1d + θ3 ẍ1d (the misprints in docs/paper-reproduction.md: the first term is
  // the jerk).
  const ReferenceSample r{0.0, 0.01, 0.2, 3.0};
  EXPECT_DOUBLE_EQ(feedforward_V(kTheta, r), 0.0803 * 3.0 + 7.97e4 * 0.01 + 36.1 * 0.2);
}

// The tanh coordinates are the original (9), (12): integrate ż_f = cosh²(z_f)[…] and
// v̇ = cosh²(v)[…] with a fine RK4 where nothing overflows, and compare tanh z_f, tanh v with the
// controller's q, w. The controller's explicit Euler converges to them as T_s shrinks.
TEST(Srise, TanhCoordinatesEquivalentToOriginalAndEulerConverges) {
  SriseGains g = test::paper_srise_gains();
  g.kr1 = 1.0;  // γ1 kr1 = 0.7: q settles near −0.1
  g.k3 = 0.1;   // kr1 k3 = 0.1: w drifts to about −0.3 in 2 s, v stays finite
  g.beta = 0.01;
  auto e_of_t = [](double t) { return 1.5 + 0.3 * std::sin(3.0 * t); };  // keeps z3 > 0
  const double t_end = 2.0;

  // Original coordinates (z_f, v) by RK4, h = 1e-5.
  auto rhs = [&](double t, double zf, double v, double& dzf, double& dv) {
    const double z3 = e_of_t(t) + std::tanh(zf);
    const double c2 = std::cosh(zf) * std::cosh(zf), cv2 = std::cosh(v) * std::cosh(v);
    dzf = c2 * (-g.gamma1 * g.kr1 * z3 - g.kr2 * std::tanh(zf));
    dv = cv2 * (-g.kr1 * g.k3 * z3 - g.beta * sign(z3));
  };
  double zf = 0, v = 0;
  const double h = 1e-5;
  for (long i = 0; i < std::lround(t_end / h); ++i) {
    const double t = i * h;
    double a1, b1, a2, b2, a3, b3, a4, b4;
    rhs(t, zf, v, a1, b1);
    rhs(t + h / 2, zf + h / 2 * a1, v + h / 2 * b1, a2, b2);
    rhs(t + h / 2, zf + h / 2 * a2, v + h / 2 * b2, a3, b3);
    rhs(t + h, zf + h * a3, v + h * b3, a4, b4);
    zf += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    v += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
  }
  const double q_ref = std::tanh(zf), w_ref = std::tanh(v);
  ASSERT_GT(std::fabs(q_ref), 0.01);  // the test exercises both states
  ASSERT_GT(std::fabs(w_ref), 0.01);

  std::vector<double> err;
  for (double T : {2e-3, 1e-3, 5e-4, 2.5e-4}) {
    SriseController c(kTheta, g, T);
    c.reset();
    const long n = std::lround(t_end / T);
    for (long k = 0; k <= n; ++k) c.step(with_unfiltered_z3(e_of_t(k * T)), ReferenceSample{});
    // After the step at t_end the internals used were those at t_end.
    err.push_back(std::fabs(c.tanh_zf() - q_ref) + std::fabs(c.tanh_v() - w_ref));
  }
  for (std::size_t i = 1; i < err.size(); ++i) {
    EXPECT_NEAR(err[i - 1] / err[i], 2.0, 0.2) << "explicit Euler is first order";
  }
  EXPECT_LT(err.back(), 1e-3);
}

TEST(Srise, ProjectionKeepsRobustTermWithinGamma1) {
  SriseGains g = test::paper_srise_gains();
  SriseController c(kTheta, g, 2e-4);
  c.reset();
  const ReferenceSample r{0.0, 0.001, 0.0, 0.0};
  const double ua = feedforward_V(kTheta, r);
  // A large positive z3 drives w to −1 and holds it there.
  for (int k = 0; k < 20000; ++k) {
    const double u = c.step(with_unfiltered_z3(50.0), r);
    EXPECT_LE(std::fabs(u - ua), g.gamma1 * (1 + 1e-12));  // rounding of (u_a + γ1 w) − u_a
  }
  EXPECT_EQ(c.tanh_v(), -1.0);
  EXPECT_GT(c.saturated_internal_steps(), 0);
  // Reverse the error: w leaves −1 on the next sample.
  c.step(with_unfiltered_z3(-50.0), r);
  c.step(with_unfiltered_z3(-50.0), r);
  EXPECT_GT(c.tanh_v(), -1.0);
}

TEST(Srise, FirstCommandIsFeedforwardAndResetRestarts) {
  SriseController c(kTheta, test::paper_srise_gains(), 2e-4);
  const ReferenceSample r{0.001, 0.01, 0.1, 1.0};
  c.reset();
  EXPECT_DOUBLE_EQ(c.step(with_unfiltered_z3(1.0), r), feedforward_V(kTheta, r));
  const double second = c.step(with_unfiltered_z3(1.0), r);
  EXPECT_NE(second, feedforward_V(kTheta, r));
  c.reset();
  EXPECT_DOUBLE_EQ(c.step(with_unfiltered_z3(1.0), r), feedforward_V(kTheta, r));
  EXPECT_DOUBLE_EQ(c.step(with_unfiltered_z3(1.0), r), second);
}

TEST(Rise, ClosedFormForConstantError) {
  RiseGains g = test::paper_rise_gains();
  const double T = 2e-4, e = 0.3;
  RiseController c(kTheta, g, T);
  c.reset();
  const ReferenceSample r{};
  for (int k = 0; k < 100; ++k) {
    // u_s = −kr1 (z3 − z3(0)) − k T (kr1 k3 z3 + β): the proportional part is 0 for constant z3.
    const double u = c.step(with_unfiltered_z3(e), r);
    EXPECT_NEAR(u, -k * T * (g.kr1 * g.k3 * e + g.beta), 1e-12) << k;
  }
  // A step in z3 shows the proportional term at once.
  const double before = c.integral_V();
  const double u = c.step(with_unfiltered_z3(e + 0.1), r);
  EXPECT_NEAR(u, -g.kr1 * 0.1 - (before + T * (g.kr1 * g.k3 * e + g.beta)), 1e-12);
}

TEST(Pid, ClosedFormAndBackCalculation) {
  PidGains g;
  g.kp = 100.0;
  g.ki = 2000.0;
  g.tracking_time_s = 0.05;
  g.u_limit_V = 0.8;
  const double T = 2e-4;
  PidController c(kTheta, g, T);
  c.reset();
  // Unsaturated: u = θ2 ẋ1d + kp e + I_k with I_k = k T ki e for a constant error e.
  const ReferenceSample r{0.001, 1e-6, 0.0, 0.0};
  const Measurement y{0.0, 1e-6, 0.0};
  for (int k = 0; k < 50; ++k) {
    const double u = c.step(y, r);
    EXPECT_NEAR(u, kTheta.theta2 * 1e-6 + g.kp * 0.001 + k * T * g.ki * 0.001, 1e-12) << k;
  }
  // Held in saturation by a large error, the integral settles where ki e = (u − sat(u))/T_t:
  // I = sat + T_t ki e − u_ff − kp e (bounded), instead of growing without end.
  c.reset();
  const ReferenceSample far{0.1, 0.0, 0.0, 0.0};
  double u = 0;
  for (int k = 0; k < 200000; ++k) u = c.step(Measurement{}, far);
  const double e = 0.1;
  EXPECT_NEAR(c.internal(0), 0.8 + g.tracking_time_s * g.ki * e - g.kp * e, 1e-6);
  EXPECT_NEAR(u, 0.8 + g.tracking_time_s * g.ki * e, 1e-6);
  g.kp = 0.0;
  EXPECT_THROW(PidController(kTheta, g, T), std::invalid_argument);
  g.kp = 1.0;
  g.tracking_time_s = 0.0;
  EXPECT_THROW(PidController(kTheta, g, T), std::invalid_argument);
}

TEST(Controllers, GainsRejectedByName) {
  SriseGains g = test::paper_srise_gains();
  g.kr1 = 0.0;
  try {
    SriseController c(kTheta, g, 2e-4);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kr1"), std::string::npos) << e.what();
  }
  RiseGains rg = test::paper_rise_gains();
  rg.beta = -1.0;
  EXPECT_THROW(RiseController(kTheta, rg, 2e-4), std::invalid_argument);
  EXPECT_THROW(RiseController(kTheta, test::paper_rise_gains(), 0.0), std::invalid_argument);
  g = test::paper_srise_gains();
  g.gamma1 = std::nan("");
  EXPECT_THROW(SriseController(kTheta, g, 2e-4), std::invalid_argument);
}

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include "hyservo/hyservo.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/theory.hpp"
#include "paper_gains.hpp"

using namespace hyservo;

namespace {

Scenario shipped(const std::string& name) {
  return load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + name + ".toml");
}

// Determinant by Gaussian elimination with partial pivoting: independent of Eigen.
double det(std::array<std::array<double, 5>, 5> a) {
  double d = 1.0;
  for (int c = 0; c < 5; ++c) {
    int p = c;
    for (int r = c + 1; r < 5; ++r) {
      if (std::fabs(a[r][c]) > std::fabs(a[p][c])) p = r;
    }
    if (a[p][c] == 0.0) return 0.0;
    if (p != c) {
      std::swap(a[p], a[c]);
      d = -d;
    }
    d *= a[c][c];
    for (int r = c + 1; r < 5; ++r) {
      const double f = a[r][c] / a[c][c];
      for (int k = c; k < 5; ++k) a[r][k] -= f * a[c][k];
    }
  }
  return d;
}

}  // namespace

// Hand-worked: θ = (1, 0, 0), k1 = k2 = k3 = kr1 = kr2 = γ1 = 1. Then by (15) as derived
// c1 = 3, c2 = (4 − 0 − 1)·1 − 6 = −3, c3 = 4, c4 = −1, c5 = 6, and Λ55 = γ1kr1 − c1 = −2.
TEST(Lambda, HandWorkedCase) {
  const Theta th{1.0, 0.0, 0.0};
  SriseGains g = test::paper_srise_gains();
  g.k1 = g.k2 = g.k3 = g.kr1 = g.kr2 = g.gamma1 = 1.0;
  const LyapunovCoefficients c = coefficients_15(th, g);
  EXPECT_DOUBLE_EQ(c.c1, 3.0);
  EXPECT_DOUBLE_EQ(c.c2, -3.0);
  EXPECT_DOUBLE_EQ(c.c3, 4.0);
  EXPECT_DOUBLE_EQ(c.c4, -1.0);
  EXPECT_DOUBLE_EQ(c.c5, 6.0);
  // The paper's printed c2 has +θ3 + k3 in the γ1kr1 bracket: (4 + 0 + 1) − 6 = −1.
  EXPECT_DOUBLE_EQ(coefficients_15(th, g, Coefficients::printed).c2, -1.0);
  const LambdaAnalysis a = lambda_20(th, g);
  const std::array<std::array<double, 5>, 5> expected = {{{1.0, -0.5, 0.0, 0.0, 0.5},
                                                          {-0.5, 1.0, -0.5, 0.5, -2.0},
                                                          {0.0, -0.5, 1.0, 0.5, 1.0},
                                                          {0.0, 0.5, 0.5, 1.0, -3.0},
                                                          {0.5, -2.0, 1.0, -3.0, -2.0}}};
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) EXPECT_DOUBLE_EQ(a.matrix[i][j], expected[i][j]) << i << "," << j;
  }
  // Eigenvalues: their sum is the trace (2), their product the determinant, and each one makes
  // Λ − λI singular. Λ55 < 0, so Λ is not positive definite.
  double sum = 0, prod = 1;
  for (double l : a.eigenvalues) {
    sum += l;
    prod *= l;
    auto shifted = expected;
    for (int i = 0; i < 5; ++i) shifted[i][i] -= l;
    EXPECT_NEAR(det(shifted), 0.0, 1e-9);
  }
  EXPECT_NEAR(sum, 2.0, 1e-12);
  EXPECT_NEAR(prod, det(expected), 1e-10);
  EXPECT_TRUE(std::is_sorted(a.eigenvalues.begin(), a.eigenvalues.end()));
  EXPECT_LT(a.lambda_min, 0.0);
  EXPECT_FALSE(a.positive_definite);
}

// The derivation is checked on the closed loop: with the derived c1…c5 the residual of (22)
// shrinks at first order as T_s halves; with the paper's printed c2 it stalls.
TEST(LyapunovIdentity, DerivedCoefficientsPassPrintedFail) {
  const Scenario s = shipped("consistent-case1");
  const IdentityCheck ok = check_lyapunov_identity(s, Coefficients::derived);
  ASSERT_EQ(ok.relative_residual.size(), 3u);
  EXPECT_TRUE(ok.applicable);
  EXPECT_TRUE(ok.converges);
  for (std::size_t i = 1; i < 3; ++i) {
    EXPECT_NEAR(ok.relative_residual[i - 1] / ok.relative_residual[i], 2.0, 0.3);
  }
  EXPECT_LT(ok.relative_residual.back(), 0.1);
  const IdentityCheck bad = check_lyapunov_identity(s, Coefficients::printed);
  EXPECT_FALSE(bad.converges);
  EXPECT_GT(bad.relative_residual.back(), 0.3);
}

// With the printed plant the 1 mm start error drives tanh v to its projection at once: (22) does
// not apply there, and the check says so instead of reporting a verdict.
TEST(LyapunovIdentity, ProjectionActiveMeansNotApplicable) {
  const IdentityCheck r = check_lyapunov_identity(shipped("paper-case1"));
  EXPECT_FALSE(r.applicable);
}

TEST(Bound13, PrintedAndConsistentCases) {
  const Bound13Check p1 = check_bound13(shipped("paper-case1"));
  EXPECT_NEAR(p1.bound.u_bar_V, 4.92e3, 0.01e3);  // docs/consistent-benchmark.md
  EXPECT_NEAR(p1.bound.velocity_term_V, 4914, 1);
  EXPECT_FALSE(p1.holds);
  EXPECT_FALSE(p1.largest_gamma1_V.has_value());
  const Bound13Check c1 = check_bound13(shipped("consistent-case1"));
  EXPECT_TRUE(c1.holds);
  EXPECT_NEAR(c1.bound.u_bar_V, 0.8, 1e-12);
  const Bound13Check c2 = check_bound13(shipped("consistent-case2"));
  EXPECT_FALSE(c2.holds);  // γ1 = u_sat leaves no room for u_a
  ASSERT_TRUE(c2.largest_gamma1_V.has_value());
  EXPECT_NEAR(*c2.largest_gamma1_V, 0.6 - c2.bound.sum_of_suprema_V, 1e-15);
}

// With nominal = true, Δ = δ = −k_t f/(A k_g) − V_t ḟ/(4 A k_g β_e), so for the window sine
// σ1 = max|δ̇| and σ2 = max|δ̈| have closed forms; the reconstruction along the run must find them.
TEST(BetaCondition, SigmasMatchClosedFormForExactModel) {
  const Scenario s = shipped("consistent-case1");
  const BetaCondition b = check_beta_condition(s);
  const PlantParameters& p = s.true_parameters;
  const double kf = p.area_m2 * p.flow_gain_m3_per_s_V;
  const double a = p.leakage_m5_per_N_s / kf;
  const double v = p.total_volume_m3 / (4 * kf * p.bulk_modulus_Pa);
  const double F = 1000.0, w = M_PI;
  // δ̇ = −a ḟ − v f̈ = −F w (a cos + (−v w) sin): amplitude F w sqrt(a² + v² w²).
  const double sigma1 = F * w * std::hypot(a, v * w);
  const double sigma2 = F * w * w * std::hypot(a, v * w);
  EXPECT_NEAR(b.sigma1_V_per_s, sigma1, 0.01 * sigma1);
  EXPECT_NEAR(b.sigma2_V_per_s2, sigma2, 0.01 * sigma2);
  EXPECT_NEAR(b.beta_min, (sigma1 + sigma2 / srise_gains(s)->k3) / srise_gains(s)->gamma1,
              0.01 * b.beta_min);
  // The jump of Δ at the window's start: v · ḟ(10⁺) = v F w.
  // (One sample step also holds the smooth change T_s δ̇, at most T_s σ1.)
  EXPECT_NEAR(b.largest_jump_V, v * F * w, s.simulation.period_s * sigma1 + 1e-3 * v * F * w);
  EXPECT_FALSE(b.holds);  // β = 0.05/49206 ≪ β_min
}

TEST(GainSearch, FindsPositiveDefiniteWhereOneExistsAndReportsNoneOtherwise) {
  // A plant and gains where Λ is positive definite (found by a coarse scan, then checked here).
  SriseGains g = test::paper_srise_gains();
  g.k1 = g.k2 = g.k3 = 1.0;
  const Theta th{1e-6, 0.1, 0.1};
  g.kr1 = 1.0;
  g.kr2 = 3.16;
  g.gamma1 = 1.0;
  ASSERT_TRUE(lambda_20(th, g).positive_definite);
  const GainSearch found = search_positive_definite_lambda(th, g, {1.0}, 4);
  EXPECT_TRUE(found.found);
  EXPECT_GT(found.lambda_min, 0.0);
  g.kr1 = found.kr1;
  g.kr2 = found.kr2;
  EXPECT_NEAR(lambda_20(th, g).lambda_min, found.lambda_min, 1e-12);
  // The paper's k1, k2, k3 on the consistent plant: nothing in the searched range.
  const GainSearch none = search_positive_definite_lambda(shipped("consistent-case1"), 2);
  EXPECT_FALSE(none.found);
  EXPECT_LT(none.lambda_min, 0.0);
}

// The analytic bounds of docs/theory.md §4 on g = γ1 kr1, with the paper's k1, k2, k3 = 50,
// 100, 50.
TEST(LambdaBounds, PaperGainsAdmitNoPositiveDefiniteLambdaOnEitherPlant) {
  for (const auto& [name, lower, upper] :
       {std::tuple{"paper-case1", 2.4e15, 450.0}, std::tuple{"consistent-case1", 4.8e10, 690.0}}) {
    const Scenario s = shipped(name);
    const SriseGains g = *srise_gains(s);
    const LambdaBounds b = lambda_20_bounds(nominal_theta(s), g.k1, g.k2, g.k3);
    EXPECT_TRUE(b.upper_applies) << name;
    EXPECT_NEAR(b.g_lower / lower, 1.0, 0.05) << name;
    EXPECT_NEAR(b.g_upper / upper, 1.0, 0.01) << name;
    EXPECT_EQ(b.q, 2) << name;  // b < 0 on both plants
    EXPECT_TRUE(b.no_positive_definite) << name;
    // The search is the cross-check: it finds nothing either.
    EXPECT_FALSE(check_theory(s, false).search->found) << name;
  }
}

// The bounds are necessary conditions: no (g, kr2) outside (g_lower, g_upper) makes Λ positive
// definite, and where Λ is positive definite g lies inside. Plants with an open interval.
TEST(LambdaBounds, NoPositiveDefinitePointOutsideTheInterval) {
  struct Case {
    Theta theta;
    double k;
  };
  for (const Case& c : {Case{{1e-6, 0.1, 0.01}, 1.0}, Case{{1e-3, 0.01, 0.001}, 1.0},
                        Case{{0.01, 0.01, 0.0}, 2.0}, Case{{1e-3, 0.01, 0.001}, 5.0}}) {
    const LambdaBounds b = lambda_20_bounds(c.theta, c.k, c.k, c.k);
    ASSERT_TRUE(b.upper_applies);
    SriseGains g = test::paper_srise_gains();
    g.k1 = g.k2 = g.k3 = c.k;
    g.gamma1 = 1.0;
    int pd = 0, outside = 0;
    for (int i = 0; i <= 100; ++i) {
      g.kr1 = std::pow(10.0, -4.0 + 0.1 * i);  // g = kr1 from 1e-4 to 1e6
      for (int j = 0; j <= 120; ++j) {
        g.kr2 = std::pow(10.0, -4.0 + 0.1 * j);
        const bool is_pd = lambda_20(c.theta, g).positive_definite;
        const bool inside = g.kr1 > b.g_lower && g.kr1 < b.g_upper;
        pd += is_pd;
        if (!inside) {
          ++outside;
          EXPECT_FALSE(is_pd) << "g " << g.kr1 << " kr2 " << g.kr2 << " outside (" << b.g_lower
                              << ", " << b.g_upper << ")";
        }
      }
    }
    EXPECT_GT(outside, 1000);
    if (b.no_positive_definite) {
      EXPECT_EQ(pd, 0);
    }
  }
  // A plant where Λ is positive definite somewhere: the point lies inside the interval.
  const Theta th{1e-6, 0.1, 0.01};
  SriseGains g = test::paper_srise_gains();
  g.k1 = g.k2 = g.k3 = 1.0;
  g.gamma1 = 1.0;
  g.kr1 = 1.0;
  g.kr2 = 1e4;
  ASSERT_TRUE(lambda_20(th, g).positive_definite);
  const LambdaBounds b = lambda_20_bounds(th, 1.0, 1.0, 1.0);
  EXPECT_FALSE(b.no_positive_definite);
  EXPECT_LT(b.g_lower, 1.0);
  EXPECT_GT(b.g_upper, 1.0);
}

TEST(CheckTheory, EveryShippedScenarioRuns) {
  for (const std::string name :
       {"paper-case1", "paper-case2", "consistent-case1", "consistent-case2"}) {
    const TheoryReport r = check_theory(shipped(name), false);
    EXPECT_TRUE(r.lambda.has_value()) << name;
    EXPECT_FALSE(r.theorem1_conditions_hold) << name;  // recorded in docs/theory.md
    EXPECT_NEAR(r.hydraulic_natural_frequency_rad_per_s, 974.55, 0.01);
  }
}

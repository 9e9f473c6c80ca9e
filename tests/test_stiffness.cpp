// Values a plant cannot be simulated with are refused with the parameters that cause it: the
// substep rule saturates instead of overflowing, sees the leakage and mechanical poles as well
// as omega_h, and a run that is non-finite in its first period is flagged as bad input.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"
#include "test_controllers.hpp"

using namespace hyservo;

namespace {

Scenario case1(const std::vector<ScenarioOverride>& overrides = {}) {
  return parse_scenario(test::scenario_text("consistent-case1"), "consistent-case1.toml",
                        overrides);
}

}  // namespace

TEST(Stiffness, SubstepRuleSaturatesForAbsurdModesInsteadOfOverflowing) {
  EXPECT_EQ(substeps_for_mode(975.0, 2e-4), 4);
  EXPECT_EQ(substeps_for_mode(1e300, 2e-4), 1'000'000'000);
  EXPECT_EQ(substeps_for_mode(std::numeric_limits<double>::infinity(), 2e-4), 1'000'000'000);
  EXPECT_EQ(substeps_for_mode(std::numeric_limits<double>::quiet_NaN(), 2e-4), 1'000'000'000);
}

TEST(Stiffness, TheFastestModeIsTheLargestOfOmegaHLeakageAndMechanicalPoles) {
  PlantParameters p;  // the table: omega_h is the fastest
  EXPECT_DOUBLE_EQ(fastest_mode_rad_per_s(p), hydraulic_natural_frequency_rad_per_s(p));
  p.bulk_modulus_Pa =
      1e13;  // the leakage pole 4 beta C_l / V_t grows with beta, omega_h with its root
  EXPECT_DOUBLE_EQ(fastest_mode_rad_per_s(p),
                   4.0 * p.bulk_modulus_Pa * p.leakage_m5_per_N_s / p.total_volume_m3);
  PlantParameters q;
  q.viscous_friction_N_s_per_m = 1e8;
  EXPECT_DOUBLE_EQ(fastest_mode_rad_per_s(q), 1e8 / q.mass_kg);
}

// An extreme bulk modulus was once reported as "flow_gain_m3_per_s_V = inf" or ended in
// bad_alloc; it is refused naming the parameter and the mode it makes too fast.
TEST(Stiffness, AnExtremeBulkModulusIsRefusedNamingIt) {
  for (const char* beta : {"1e13", "1e30", "1e300"}) {
    try {
      (void)case1({{"plant.bulk_modulus_Pa", beta}});
      ADD_FAILURE() << beta << " was accepted";
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("RK4 substeps per period"), std::string::npos) << what;
      EXPECT_NE(what.find("bulk_modulus_Pa = " + std::string(beta).replace(1, 1, "e+")),
                std::string::npos)
          << what;
      EXPECT_EQ(what.find("flow_gain_m3_per_s_V = inf"), std::string::npos) << what;
    }
  }
}

// Stiffness from an actuator option or a model's own chambers is refused naming that element
// and its keys, not only the hydraulic parameters (issue 45: single-rod-case1 with a 1e5 N
// Coulomb friction named bulk_modulus_Pa and the rest).
TEST(Stiffness, StiffnessFromAnActuatorOptionIsRefusedNamingIt) {
  auto refusal = [](const char* scenario, const std::vector<ScenarioOverride>& o) {
    try {
      (void)parse_scenario(test::scenario_text(scenario), std::string(scenario) + ".toml", o);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string friction = refusal("single-rod-case1", {{"plant.friction.coulomb_N", "1e5"}});
  EXPECT_NE(friction.find("[plant.friction] (F_C + F_S) / (v_eps m)"), std::string::npos)
      << friction;
  EXPECT_NE(friction.find("coulomb_N = 100000"), std::string::npos) << friction;
  EXPECT_NE(friction.find("rod_side_area_m2 = "), std::string::npos) << friction;  // its chambers
  const std::string spool = refusal("consistent-case1", {{"plant.spool", "{bandwidth_hz = 1e7}"}});
  EXPECT_NE(spool.find("[plant.spool] omega_v"), std::string::npos) << spool;
}

TEST(Stiffness, ARunNonFiniteInItsFirstPeriodIsFlaggedALaterOneIsNot) {
  Scenario s = case1({{"simulation.horizon_s", "0.1"}});
  const PlantModel plant = make_plant(s);
  test::NanFrom at_start(0), later(5);
  const SimulationResult a =
      simulate(plant, s.nominal_parameters, at_start, s.trajectory, s.disturbance, s.simulation);
  EXPECT_FALSE(a.completed);
  EXPECT_TRUE(a.not_finite_from_start) << a.failure;
  const SimulationResult b =
      simulate(plant, s.nominal_parameters, later, s.trajectory, s.disturbance, s.simulation);
  EXPECT_FALSE(b.completed);
  EXPECT_FALSE(b.not_finite_from_start) << b.failure;
}

// Above kForwardCompositionSubsteps the period map is built by powers of T in O(n); it is still
// RK4 exactly, up to rounding: n stage-by-stage substeps give the same state.
TEST(Rk4, PropagatorAboveTheForwardLimitMatchesStageByStageRk4) {
  const LinearValvePlant plant{PlantParameters{}};
  for (const int n : {33, 200, 10000}) {
    const double h = 2e-4 / n;
    const LinearRk4Propagator prop(plant, h, n);
    const PlantState x{0.003, -0.02, 2.5e5};
    std::vector<double> f(static_cast<std::size_t>(2 * n + 1));
    for (std::size_t j = 0; j < f.size(); ++j) {
      f[j] = 300.0 * std::sin(0.7e-2 * static_cast<double>(j));
    }
    PlantState y = x;
    for (int st = 0; st < n; ++st) {
      const auto j = static_cast<std::size_t>(2 * st);
      y = rk4_step(plant, y, 0.3, f[j], f[j + 1], f[j + 2], 0.0, h);
    }
    const PlantState z = prop.advance(x, 0.3, f);
    EXPECT_NEAR(z.y_m, y.y_m, 1e-15) << n;
    EXPECT_NEAR(z.v_m_per_s, y.v_m_per_s, 1e-12) << n;
    EXPECT_NEAR(z.pL_Pa, y.pL_Pa, 1e-6 * std::max(1.0, std::fabs(y.pL_Pa) * 1e-9)) << n;
  }
}

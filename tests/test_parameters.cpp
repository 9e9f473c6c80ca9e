#include <gtest/gtest.h>

#include <stdexcept>

#include "hyservo/core/parameters.hpp"

using namespace hyservo;

// θ of (5) from the paper's table, computed by hand (docs/consistent-benchmark.md):
// θ1 = 30·7.96e-5 / (4·9e-4·1.18e-8·7e8) = 0.080306699
// θ2 = 9e-4/1.18e-8 + 9e-12·4000/(9e-4·1.18e-8) = 76271.186 + 3389.831 = 79661.017
// θ3 = 9e-12·30/(9e-4·1.18e-8) + 4000·7.96e-5/(4·9e-4·1.18e-8·7e8) = 25.423729 + 10.707560
TEST(Theta, PaperTableByHand) {
  const Theta t = theta_from(paper_table_parameters());
  EXPECT_NEAR(t.theta1, 0.0803066990, 1e-9);
  EXPECT_NEAR(t.theta2, 79661.0169, 1e-3);
  EXPECT_NEAR(t.theta3, 36.1312887, 1e-6);
}

TEST(Theta, EveryThetaScalesWithInverseFlowGain) {
  PlantParameters p = paper_table_parameters();
  const Theta a = theta_from(p);
  p.flow_gain_m3_per_s_V *= 4.0;
  const Theta b = theta_from(p);
  EXPECT_DOUBLE_EQ(a.theta1 / 4.0, b.theta1);
  EXPECT_DOUBLE_EQ(a.theta2 / 4.0, b.theta2);
  EXPECT_DOUBLE_EQ(a.theta3 / 4.0, b.theta3);
}

TEST(Theta, HydraulicNaturalFrequency) {
  // sqrt(4·7e8·(9e-4)²/(7.96e-5·30)) = 974.55 rad/s
  EXPECT_NEAR(hydraulic_natural_frequency_rad_per_s(paper_table_parameters()), 974.5505, 1e-3);
}

TEST(Theta, DesignModelModesMatchPhysics) {
  // ω_n² = θ2/θ1 = 4β_e (A² + k_t B)/(V_t m): the hydraulic mode, stiffened by leakage·friction.
  const PlantParameters p = paper_table_parameters();
  const DesignModelModes m = design_model_modes(theta_from(p));
  const double wn2 = 4 * p.bulk_modulus_Pa *
                     (p.area_m2 * p.area_m2 + p.leakage_m5_per_N_s * p.viscous_friction_N_s_per_m) /
                     (p.total_volume_m3 * p.mass_kg);
  EXPECT_NEAR(m.natural_frequency_rad_per_s * m.natural_frequency_rad_per_s, wn2, 1e-6 * wn2);
  EXPECT_GT(m.damping_ratio, 0.0);
  EXPECT_LT(m.damping_ratio, 1.0);
}

TEST(PlantParameters, RejectsNonPhysicalValuesByName) {
  PlantParameters p = paper_table_parameters();
  p.mass_kg = -1.0;
  try {
    p.validate();
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mass_kg"), std::string::npos) << e.what();
  }
  p = paper_table_parameters();
  p.return_pressure_Pa = p.supply_pressure_Pa;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = paper_table_parameters();
  p.leakage_m5_per_N_s = -1e-12;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  EXPECT_NO_THROW(paper_table_parameters().validate());
}

// A table's kStructDefault is the struct's member initializer, read when the table is built (at
// compile time); a required field stays required; an explicit default stays itself.
namespace {
struct Tiny {
  double a = 2.5;
  int n = 7;
  double b = 0.0;
};
inline constexpr Field<Tiny> kTinyFields[] = {
    {{"a", "s", Range::positive(), kStructDefault, "a"}, &Tiny::a},
    {{"n", "", Range::positive(), kStructDefault, "n", TuneScale::none, false, FieldKind::integer},
     &Tiny::n},
    {{"b", "m", Range::any(), std::nullopt, "b"}, &Tiny::b}};
static_assert(*kTinyFields[0].info.default_value == 2.5);
static_assert(*kTinyFields[1].info.default_value == 7.0);
static_assert(!kTinyFields[2].info.default_value);
}  // namespace

TEST(Fields, DefaultsAreTheStructsOwn) {
  const PlantParameters p{};
  for (const FieldInfo& f : plant_parameter_fields()) {
    if (!f.default_value) continue;
    const double PlantParameters::*m = field_member(kPlantParameterFields, f.name);
    EXPECT_EQ(*f.default_value, p.*m) << f.name;
  }
  EXPECT_EQ(*kPlantParameterFields[7].info.default_value, 21e6);  // P_s
  EXPECT_FALSE(kPlantParameterFields[0].info.default_value);      // m: required
  EXPECT_EQ(kTinyFields[2].info.default_value.value_or(-1.0), -1.0);
  EXPECT_EQ(kTinyFields[0].info.default_value.optional(), std::optional<double>(2.5));
}

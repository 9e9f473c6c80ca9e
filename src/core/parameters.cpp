#include "hyservo/core/parameters.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hyservo {
void PlantParameters::validate() const {
  validate_fields("plant parameter", *this, kPlantParameterFields);
  if (!(supply_pressure_Pa > return_pressure_Pa)) {
    throw std::invalid_argument(
        "plant parameter supply_pressure_Pa = " + format_number(supply_pressure_Pa) +
        " is out of range: expected > return_pressure_Pa = " + format_number(return_pressure_Pa));
  }
}

std::span<const FieldInfo> plant_parameter_fields() {
  static const std::vector<FieldInfo> infos = field_infos(kPlantParameterFields);
  return infos;
}

PlantParameters paper_table_parameters() {
  return PlantParameters{};
}

Theta theta_from(const PlantParameters& p) noexcept {
  const double a_kg = p.area_m2 * p.flow_gain_m3_per_s_V;
  const double compliance = p.total_volume_m3 / (4.0 * p.bulk_modulus_Pa);
  return Theta{
      p.mass_kg * compliance / a_kg,
      p.area_m2 / p.flow_gain_m3_per_s_V +
          p.leakage_m5_per_N_s * p.viscous_friction_N_s_per_m / a_kg,
      p.leakage_m5_per_N_s * p.mass_kg / a_kg + p.viscous_friction_N_s_per_m * compliance / a_kg,
  };
}

void ThetaBox::include(const Theta& t) noexcept {
  low = {std::min(low.theta1, t.theta1), std::min(low.theta2, t.theta2),
         std::min(low.theta3, t.theta3)};
  high = {std::max(high.theta1, t.theta1), std::max(high.theta2, t.theta2),
          std::max(high.theta3, t.theta3)};
}

bool ThetaBox::contains(const Theta& t) const noexcept {
  return low.theta1 <= t.theta1 && t.theta1 <= high.theta1 && low.theta2 <= t.theta2 &&
         t.theta2 <= high.theta2 && low.theta3 <= t.theta3 && t.theta3 <= high.theta3;
}

double pressure_gain_Pa_per_m3(const PlantParameters& p) noexcept {
  return 4.0 * p.bulk_modulus_Pa / p.total_volume_m3;
}

double leakage_pole_per_s(const PlantParameters& p) noexcept {
  return 4.0 * p.bulk_modulus_Pa * p.leakage_m5_per_N_s / p.total_volume_m3;
}

double hydraulic_natural_frequency_rad_per_s(const PlantParameters& p) noexcept {
  return std::sqrt(4.0 * p.bulk_modulus_Pa * p.area_m2 * p.area_m2 /
                   (p.total_volume_m3 * p.mass_kg));
}

double fastest_mode_rad_per_s(const PlantParameters& p) noexcept {
  const double mechanical_pole = p.viscous_friction_N_s_per_m / p.mass_kg;
  return std::max(
      {hydraulic_natural_frequency_rad_per_s(p), leakage_pole_per_s(p), mechanical_pole});
}

DesignModelModes design_model_modes(const Theta& t) noexcept {
  return DesignModelModes{std::sqrt(t.theta2 / t.theta1),
                          t.theta3 / (2.0 * std::sqrt(t.theta1 * t.theta2))};
}

double PlantParameters::*plant_parameter(std::string_view name) noexcept {
  return field_member(kPlantParameterFields, name);
}

std::string plant_stiffness_text(const PlantParameters& p) {
  return "omega_h = sqrt(4 beta_e A^2 / (V_t m)) = " +
         format_number(hydraulic_natural_frequency_rad_per_s(p)) +
         " rad/s, 4 beta_e C_l / V_t = " + format_number(leakage_pole_per_s(p)) +
         " 1/s, B/m = " + format_number(p.viscous_friction_N_s_per_m / p.mass_kg) +
         " 1/s; from bulk_modulus_Pa = " + format_number(p.bulk_modulus_Pa) +
         ", area_m2 = " + format_number(p.area_m2) +
         ", total_volume_m3 = " + format_number(p.total_volume_m3) +
         ", mass_kg = " + format_number(p.mass_kg) +
         ", leakage_m5_per_N_s = " + format_number(p.leakage_m5_per_N_s) +
         ", viscous_friction_N_s_per_m = " + format_number(p.viscous_friction_N_s_per_m);
}

}  // namespace hyservo

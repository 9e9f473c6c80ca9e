#include "hyservo/parameters.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hyservo {
namespace {

void require(bool ok, const char* name, double value, const char* expected) {
  if (!ok) {
    throw std::invalid_argument(std::string("plant parameter ") + name + " = " +
                                std::to_string(value) + " is out of range: expected " + expected);
  }
}

}  // namespace

void PlantParameters::validate() const {
  auto finite_positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  require(finite_positive(mass_kg), "mass_kg", mass_kg, "> 0");
  require(std::isfinite(viscous_friction_N_s_per_m) && viscous_friction_N_s_per_m >= 0.0,
          "viscous_friction_N_s_per_m", viscous_friction_N_s_per_m, ">= 0");
  require(finite_positive(area_m2), "area_m2", area_m2, "> 0");
  require(finite_positive(total_volume_m3), "total_volume_m3", total_volume_m3, "> 0");
  require(finite_positive(bulk_modulus_Pa), "bulk_modulus_Pa", bulk_modulus_Pa, "> 0");
  require(finite_positive(flow_gain_m3_per_s_V), "flow_gain_m3_per_s_V", flow_gain_m3_per_s_V,
          "> 0");
  require(std::isfinite(leakage_m5_per_N_s) && leakage_m5_per_N_s >= 0.0, "leakage_m5_per_N_s",
          leakage_m5_per_N_s, ">= 0");
  require(std::isfinite(return_pressure_Pa) && return_pressure_Pa >= 0.0, "return_pressure_Pa",
          return_pressure_Pa, ">= 0");
  require(std::isfinite(supply_pressure_Pa) && supply_pressure_Pa > return_pressure_Pa,
          "supply_pressure_Pa", supply_pressure_Pa, "> return_pressure_Pa");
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

double hydraulic_natural_frequency_rad_per_s(const PlantParameters& p) noexcept {
  return std::sqrt(4.0 * p.bulk_modulus_Pa * p.area_m2 * p.area_m2 /
                   (p.total_volume_m3 * p.mass_kg));
}

DesignModelModes design_model_modes(const Theta& t) noexcept {
  return DesignModelModes{std::sqrt(t.theta2 / t.theta1),
                          t.theta3 / (2.0 * std::sqrt(t.theta1 * t.theta2))};
}

double PlantParameters::*plant_parameter(std::string_view name) noexcept {
  for (const PlantParameterField& f : kPlantParameterFields) {
    if (name == f.name) return f.member;
  }
  return nullptr;
}

}  // namespace hyservo

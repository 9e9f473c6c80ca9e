// What `hyservo identify` writes (identify.hpp): the identified scenario fragment, the JSON of
// the estimates and tests, and the fit as CSV.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "identify_detail.hpp"

namespace hyservo {

namespace {

// The relative standard errors of m, B and k_g that the covariance of θ gives (delta method,
// physical_from_theta() differentiated by central differences).
std::array<double, 3> relative_errors(const ThetaEstimate& e, const PlantParameters& fixed) {
  const double th[3] = {e.theta.theta1, e.theta.theta2, e.theta.theta3};
  const double se[3] = {e.standard_error.theta1, e.standard_error.theta2, e.standard_error.theta3};
  auto values = [&](const double* t) {
    const PlantParameters p = physical_from_theta({t[0], t[1], t[2]}, fixed);
    return Eigen::Vector3d(p.mass_kg, p.viscous_friction_N_s_per_m, p.flow_gain_m3_per_s_V);
  };
  Eigen::Matrix3d J, cov;
  for (int j = 0; j < 3; ++j) {
    double plus[3] = {th[0], th[1], th[2]}, minus[3] = {th[0], th[1], th[2]};
    plus[j] *= 1.0 + 1e-6;
    minus[j] *= 1.0 - 1e-6;
    J.col(j) = (values(plus) - values(minus)) / (2e-6 * th[j]);
    for (int i = 0; i < 3; ++i) cov(i, j) = e.correlation[i][j] * se[i] * se[j];
  }
  const Eigen::Vector3d v = values(th);
  const Eigen::Vector3d sd = (J * cov * J.transpose()).diagonal().cwiseSqrt();
  return {sd(0) / v(0), sd(1) / std::max(v(1), 1e-300), sd(2) / v(2)};
}

}  // namespace

std::string identified_fragment(const Identification& id, const PlantParameters& fixed,
                                const std::string& log_source) {
  const ThetaEstimate& e = id.output_error;
  const PlantParameters p = physical_from_theta(e.theta, fixed);
  const std::array<double, 3> rel = relative_errors(e, fixed);
  const int level = static_cast<int>(std::lround(100.0 * id.confidence));
  std::ostringstream os;
  os << "# Identified by hyservo identify from " << log_source
     << ": the design model (5), output error.\n";
  const char* names[3] = {"theta1", "theta2", "theta3"};
  const char* units[3] = {"V*s^3/m", "V*s/m", "V*s^2/m"};
  const double th[3] = {e.theta.theta1, e.theta.theta2, e.theta.theta3};
  const double se[3] = {e.standard_error.theta1, e.standard_error.theta2, e.standard_error.theta3};
  for (int i = 0; i < 3; ++i) {
    os << "#   " << names[i] << " = " << format_number(th[i]) << " " << units[i] << " +- "
       << format_number(id.z * se[i]) << " (" << level << " % interval)\n";
  }
  os << "#   NRMSE fit " << format_number(id.nrmse_fit_percent) << " %, residual rms "
     << format_number(id.residual_rms_m)
     << " m; residuals white: " << (id.residuals_white ? "yes" : "no")
     << ", independent of u: " << (id.residuals_independent ? "yes" : "no") << "\n"
     << "# m, B and k_g give that theta with the scenario's area_m2, total_volume_m3,\n"
     << "# bulk_modulus_Pa and leakage_m5_per_N_s (which u and x1 cannot tell apart).\n"
     << "[nominal]\n"
     << "mass_kg = " << format_number(p.mass_kg) << "\n"
     << "viscous_friction_N_s_per_m = " << format_number(p.viscous_friction_N_s_per_m) << "\n"
     << "flow_gain_m3_per_s_V = " << format_number(p.flow_gain_m3_per_s_V) << "\n\n"
     << "# The " << level << " % intervals as relative half-widths (at most 0.95) of the true\n"
     << "# plant's m, B and k_g, for montecarlo and tune.\n"
     << "[uncertainty.plant]\n";
  const char* keys[3] = {"mass_kg", "viscous_friction_N_s_per_m", "flow_gain_m3_per_s_V"};
  for (int i = 0; i < 3; ++i) {
    os << keys[i] << " = " << format_number(std::min(0.95, id.z * rel[i])) << "\n";
  }
  return os.str();
}

namespace {

nlohmann::json estimate_json(const ThetaEstimate& e, double z, bool intervals) {
  nlohmann::json j = {{"theta1_V_s3_per_m", e.theta.theta1},
                      {"theta2_V_s_per_m", e.theta.theta2},
                      {"theta3_V_s2_per_m", e.theta.theta3}};
  if (!intervals) return j;
  j["standard_error"] = {e.standard_error.theta1, e.standard_error.theta2, e.standard_error.theta3};
  j["interval_half_width"] = {z * e.standard_error.theta1, z * e.standard_error.theta2,
                              z * e.standard_error.theta3};
  j["correlation"] = e.correlation;
  return j;
}

}  // namespace

nlohmann::json identification_json(const Identification& id, const MeasuredLog& log) {
  const DesignModelModes modes = design_model_modes(id.output_error.theta);
  return {{"log", log.source},
          {"rows", log.u_V.size()},
          {"period_s", log.period_s},
          {"model", "design model (5): theta1 x1''' + theta3 x1'' + theta2 x1' = u"},
          {"equation_error", estimate_json(id.equation_error, id.z, false)},
          {"regressor_condition", id.regressor_condition},
          {"output_error", estimate_json(id.output_error, id.z, true)},
          {"confidence", id.confidence},
          {"initial_state",
           {{"x1_m", id.initial_state[0]},
            {"x2_m_per_s", id.initial_state[1]},
            {"x3_m_per_s2", id.initial_state[2]}}},
          {"natural_frequency_rad_per_s", modes.natural_frequency_rad_per_s},
          {"damping_ratio", modes.damping_ratio},
          {"nrmse_fit_percent", id.nrmse_fit_percent},
          {"residual_rms_m", id.residual_rms_m},
          {"residual_autocorrelation", id.residual_autocorrelation},
          {"residual_input_correlation", id.residual_input_correlation},
          {"correlation_band", id.correlation_band},
          {"residuals_white", id.residuals_white},
          {"residuals_independent_of_u", id.residuals_independent},
          {"evaluations", id.evaluations},
          {"converged", id.converged}};
}

std::string identification_fit_csv(const Identification& id, const MeasuredLog& log) {
  std::ostringstream os;
  os.precision(17);
  os << "time_s,u_V,x1_m,x1_model_m,residual_m\n";
  for (std::size_t k = 0; k < log.u_V.size(); ++k) {
    os << static_cast<double>(k) * log.period_s << ',' << log.u_V[k] << ',' << log.x1_m[k] << ','
       << id.simulated_x1_m[k] << ',' << log.x1_m[k] - id.simulated_x1_m[k] << '\n';
  }
  return os.str();
}

nlohmann::json plant_fit_json(const PlantFit& fit) {
  nlohmann::json parameters = nlohmann::json::object(), set = nlohmann::json::array();
  for (std::size_t i = 0; i < fit.names.size(); ++i) {
    parameters[fit.names[i]] = {{"value", fit.values[i]},
                                {"standard_error", fit.standard_errors[i]},
                                {"interval_half_width", fit.checks.z * fit.standard_errors[i]}};
    set.push_back("plant." + fit.names[i] + "=" + format_number(fit.values[i]));
  }
  const Identification& c = fit.checks;
  return {{"model", fit.model},
          {"parameters", parameters},
          {"correlation", fit.correlation},
          {"x1_offset_m", fit.x1_offset_m},
          {"set", set},
          {"nrmse_fit_percent", c.nrmse_fit_percent},
          {"residual_rms_m", c.residual_rms_m},
          {"residual_autocorrelation", c.residual_autocorrelation},
          {"residual_input_correlation", c.residual_input_correlation},
          {"correlation_band", c.correlation_band},
          {"residuals_white", c.residuals_white},
          {"residuals_independent_of_u", c.residuals_independent},
          {"evaluations", fit.evaluations},
          {"converged", fit.converged}};
}

std::string plant_fit_comment(const PlantFit& fit) {
  const int level = static_cast<int>(std::lround(100.0 * fit.checks.confidence));
  std::ostringstream os;
  os << "\n# The plant model's own fit (model = \"" << fit.model << "\", output error): NRMSE fit "
     << format_number(fit.checks.nrmse_fit_percent)
     << " %, residuals white: " << (fit.checks.residuals_white ? "yes" : "no")
     << ". Its values belong in the scenario's\n"
     << "# [plant] table (or hyservo run --set plant.KEY=VALUE):\n";
  for (std::size_t i = 0; i < fit.names.size(); ++i) {
    os << "#   " << fit.names[i] << " = " << format_number(fit.values[i]) << "  # +- "
       << format_number(fit.checks.z * fit.standard_errors[i]) << " (" << level << " %)\n";
  }
  return os.str();
}

}  // namespace hyservo

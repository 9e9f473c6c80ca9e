#include "hyservo/io/output.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <type_traits>

#include "hyservo/control/bound.hpp"
#include "hyservo/core/version.hpp"
#include "hyservo/theory/theory.hpp"

namespace hyservo {

using nlohmann::json;

namespace {
json optional_number(const std::optional<double>& v) {
  return v ? json(*v) : json(nullptr);
}

}  // namespace

json plant_json(const PlantParameters& p) {
  return fields_json(p, kPlantParameterFields);
}

json theta_json(const Theta& t) {
  return json{{"theta1_V_s3_per_m", t.theta1},
              {"theta2_V_s_per_m", t.theta2},
              {"theta3_V_s2_per_m", t.theta3}};
}

json metrics_json(const Metrics& m) {
  json j = json::object();
  for (const MetricInfo& info : kMetrics) {
    const std::string key(info.name);
    std::visit(
        [&](auto member) {
          using T = std::remove_cvref_t<decltype(m.*member)>;
          if constexpr (std::is_same_v<T, std::optional<double>>) {
            j[key] = optional_number(m.*member);
          } else {
            j[key] = m.*member;
          }
        },
        info.member);
  }
  return j;
}

json controller_styles(const std::vector<std::string>& names) {
  json styles = json::object();
  for (const std::string& n : names) {
    if (const ControllerSpec* spec = Registry::instance().controller(n)) {
      styles[n] = {{"label", spec->label},
                   {"color", spec->color},
                   {"line_style", spec->line_style},
                   {"order", spec->order}};
    }
  }
  return styles;
}

json metrics_schema() {
  json metrics = json::array();
  for (const MetricInfo& info : kMetrics) {
    metrics.push_back({{"name", info.name},
                       {"unit", info.unit},
                       {"label", info.label},
                       {"description", info.description},
                       {"display_scale", info.display_scale},
                       {"display_unit", info.display_unit},
                       {"distribution", info.distribution}});
  }
  return metrics;
}

namespace {
std::optional<double> optional_from(const json& j, const char* key) {
  const json& v = j.at(key);
  return v.is_null() ? std::nullopt : std::optional<double>(v.get<double>());
}
}  // namespace

PlantParameters plant_from_json(const json& j) {
  PlantParameters p;
  for (const Field<PlantParameters>& f : kPlantParameterFields) {
    p.*f.real() = j.at(std::string(f.info.name)).get<double>();
  }
  return p;
}

Metrics metrics_from_json(const json& j) {
  Metrics m;
  for (const MetricInfo& info : kMetrics) {
    const std::string key(info.name);
    std::visit(
        [&](auto member) {
          using T = std::remove_cvref_t<decltype(m.*member)>;
          if constexpr (std::is_same_v<T, std::optional<double>>) {
            m.*member = optional_from(j, key.c_str());
          } else if constexpr (std::is_integral_v<T>) {
            // A count read from a file: an integer in range, never a number converted to one
            // (1e30 into a long is undefined behaviour).
            const json& v = j.at(key);
            if (!v.is_number_integer() ||
                (v.is_number_unsigned() &&
                 v.get<std::uint64_t>() >
                     static_cast<std::uint64_t>(std::numeric_limits<T>::max()))) {
              throw std::invalid_argument(key + " = " + v.dump() + ": expected an integer");
            }
            m.*member = v.get<T>();
          } else {
            m.*member = j.at(key).get<T>();
          }
        },
        info.member);
  }
  return m;
}

json controller_summary_json(const Scenario& s, const SimulationResult& r) {
  json cj;
  if (const ControllerSetup* setup = s.find_controller(r.controller)) {
    const ControllerSpec& spec = controller_spec(r.controller);
    json gains = json::object();
    for (std::size_t i = 0; i < spec.fields.size(); ++i) {
      gains[std::string(spec.fields[i].name)] = setup->gains[i];
    }
    cj["gains"] = gains;
    if (spec.summary) cj.merge_patch(spec.summary(controller_context(s), setup->gains));
  }
  cj["substeps"] = r.substeps;
  cj["completed"] = r.completed;
  cj["failure"] = r.completed ? json(nullptr) : json(r.failure);
  cj.update(metrics_json(r.metrics));
  return cj;
}

json summary_json(const Scenario& s, const std::vector<SimulationResult>& runs,
                  const std::vector<ClaimVerdict>& claims, const SeriesRecord* series) {
  json j;
  j["hyservo_version"] = kVersion;
  j["scenario"] = s.name;
  j["description"] = s.description;
  j["source"] = s.source;
  j["overrides"] = json::array();
  for (const ScenarioOverride& o : s.overrides) j["overrides"].push_back(o.key + "=" + o.value);
  j["plant_model"] = s.plant_model;
  // What the true plant has beyond the design model, when anything (actuation.hpp).
  if (s.actuator.spool.active())
    j["plant_options"]["spool"] = fields_json(s.actuator.spool, kSpoolFields);
  if (s.actuator.friction.active()) {
    j["plant_options"]["friction"] = fields_json(s.actuator.friction, kFrictionFields);
  }
  if (s.actuator.end_stops.active()) {
    j["plant_options"]["end_stops"] = fields_json(s.actuator.end_stops, kEndStopFields);
  }
  j["parameters"] = {{"true", plant_json(s.true_parameters)},
                     {"nominal", plant_json(s.nominal_parameters)},
                     {"theta_true", theta_json(theta_from(s.true_parameters))},
                     {"theta_nominal", theta_json(nominal_theta(s))},
                     {"hydraulic_natural_frequency_rad_per_s",
                      hydraulic_natural_frequency_rad_per_s(s.true_parameters)}};
  if (s.flow_gain_sizing) {
    const FlowGainSizing& g = *s.flow_gain_sizing;
    j["flow_gain_sizing"] = {
        {"table_flow_gain_m3_per_s_V", g.table_flow_gain_m3_per_s_V},
        {"sized_flow_gain_m3_per_s_V", g.sized_flow_gain_m3_per_s_V},
        {"factor", g.sized_flow_gain_m3_per_s_V / g.table_flow_gain_m3_per_s_V},
        {"u_sat_V", g.u_sat_V},
        {"gamma1_V", g.gamma1_V},
        {"horizon_s", g.horizon_s}};
  }
  j["volt_gain_scale"] = s.volt_gain_scale;
  if (const auto w = s.disturbance.window()) {
    j["disturbance_window_s"] = {w->first, w->second};
  } else {
    j["disturbance_window_s"] = nullptr;
  }
  const SimulationConfig& c = s.simulation;
  j["metric_windows"] = fields_json(c.windows, kMetricWindowFields);
  j["simulation"] = fields_json(c, kSimulationFields);
  j["simulation"]["initial"] = fields_json(c.initial, kInitialStateFields);
  if (series != nullptr) {
    j["series"] = {{"every", series->every},
                   {"interval_s", series->every * series->period_s},
                   {"chosen", series->chosen},
                   {"metrics", "computed on every period"}};
  }
  json controllers = json::object();
  for (const SimulationResult& r : runs) controllers[r.controller] = controller_summary_json(s, r);
  j["controllers"] = controllers;
  // What the numbers are: the report reads labels, units and styles from here.
  std::vector<std::string> names;
  names.reserve(runs.size());
  for (const SimulationResult& r : runs) names.push_back(r.controller);
  j["schema"] = {{"metrics", metrics_schema()}, {"controllers", controller_styles(names)}};
  json cl = json::array();
  for (const ClaimVerdict& v : claims) {
    cl.push_back({{"id", v.id},
                  {"claim", v.claim},
                  {"criterion", v.criterion},
                  {"verdict", verdict_name(v.verdict)},
                  {"evidence", v.evidence}});
  }
  j["claims"] = cl;
  return j;
}

json margins_json(const LoopMargins& m) {
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"gain_margin_dB", number(m.gain_margin_dB)},
          {"phase_crossover_Hz", number(m.phase_crossover_Hz)},
          {"phase_margin_deg", number(m.phase_margin_deg)},
          {"gain_crossover_Hz", number(m.gain_crossover_Hz)},
          {"bandwidth_Hz", number(m.bandwidth_Hz)},
          {"peak_sensitivity", number(m.peak_sensitivity)},
          {"peak_sensitivity_Hz", number(m.peak_sensitivity_Hz)}};
}

namespace {

json bound13_json(const Bound13Check& check) {
  const auto& b = check.bound;
  return {{"jerk_term_V", b.jerk_term_V},
          {"velocity_term_V", b.velocity_term_V},
          {"acceleration_term_V", b.acceleration_term_V},
          {"sum_of_suprema_V", b.sum_of_suprema_V},
          {"max_abs_feedforward_V", b.max_abs_feedforward_V},
          {"gamma1_V", b.gamma1_V},
          {"u_bar_V", b.u_bar_V},
          {"u_sat_V", check.u_sat_V},
          {"holds", check.holds},
          {"largest_gamma1_V", optional_number(check.largest_gamma1_V)}};
}

json beta_json(const BetaCondition& be) {
  return {{"sigma1_V_per_s", be.sigma1_V_per_s},
          {"sigma2_V_per_s2", be.sigma2_V_per_s2},
          {"beta_min", be.beta_min},
          {"beta", be.beta},
          {"holds", be.holds},
          {"largest_jump_of_delta_V", be.largest_jump_V},
          {"run_completed", be.run_completed}};
}

json identity_json(const IdentityCheck& id) {
  return {{"periods_s", id.periods_s},
          {"relative_residual", id.relative_residual},
          {"used_fraction", id.used_fraction},
          {"initial_position_error_m", id.initial_position_error_m},
          {"applicable", id.applicable},
          // No verdict where the check does not apply (a reader would take "converges": true
          // for a pass).
          {"converges", id.applicable ? nlohmann::json(id.converges) : nlohmann::json(nullptr)}};
}

json lambda_bounds_json(const LambdaBounds& lb) {
  return {{"g_is", "gamma1 * kr1"},
          {"g_lower_15_minor", lb.g_lower},
          {"g_upper_34_45_minors",
           lb.upper_applies ? nlohmann::json(lb.g_upper) : nlohmann::json(nullptr)},
          {"a", lb.a},
          {"b", lb.b},
          {"q", lb.q},
          {"upper_applies", lb.upper_applies},
          {"no_positive_definite_gains", lb.no_positive_definite}};
}

json lambda_search_json(const GainSearch& g) {
  return {{"found_positive_definite", g.found},
          {"best_lambda_min", g.lambda_min},
          {"kr1", g.kr1},
          {"kr2", g.kr2},
          {"gamma1", g.gamma1},
          {"kr1_range", {g.kr1_min, g.kr1_max}},
          {"kr2_range", {g.kr2_min, g.kr2_max}},
          {"points", g.points}};
}

json loops_json(const std::vector<LoopCheck>& checks) {
  json loops = json::object();
  for (const LoopCheck& l : checks) {
    loops[l.controller] = margins_json(l.margins);
    loops[l.controller]["closed_loop_spectral_radius"] = l.spectral_radius;
    loops[l.controller]["stable"] = l.spectral_radius < 1.0;
    loops[l.controller]["left_out"] = l.left_out;
  }
  return loops;
}

}  // namespace

json theory_json(const TheoryReport& r) {
  json j;
  j["scenario"] = r.scenario;
  j["theta_nominal"] = theta_json(r.theta_nominal);
  j["hydraulic_natural_frequency_rad_per_s"] = r.hydraulic_natural_frequency_rad_per_s;
  j["design_model_natural_frequency_rad_per_s"] = r.modes.natural_frequency_rad_per_s;
  j["design_model_damping_ratio"] = r.modes.damping_ratio;
  j["bound13"] = bound13_json(r.bound13);
  if (r.coefficients) {
    const auto& c = *r.coefficients;
    j["coefficients_15"] = {{"c1", c.c1}, {"c2", c.c2}, {"c3", c.c3}, {"c4", c.c4}, {"c5", c.c5}};
  }
  if (r.lambda) {
    j["lambda_20"] = {{"matrix", r.lambda->matrix},
                      {"eigenvalues", r.lambda->eigenvalues},
                      {"lambda_min", r.lambda->lambda_min},
                      {"positive_definite", r.lambda->positive_definite}};
  }
  if (r.beta) j["beta_condition_17"] = beta_json(*r.beta);
  if (r.identity) j["lyapunov_identity_22"] = identity_json(*r.identity);
  if (r.bounds) j["lambda_20_bounds"] = lambda_bounds_json(*r.bounds);
  if (r.search) j["lambda_search"] = lambda_search_json(*r.search);
  j["theorem1_conditions_hold"] = r.theorem1_conditions_hold;
  j["linearised_loops"] = loops_json(r.loops);
  return j;
}

void write_summary(const std::filesystem::path& path, const Scenario& s,
                   const std::vector<SimulationResult>& runs,
                   const std::vector<ClaimVerdict>& claims, const SeriesRecord* series) {
  write_file_atomically(path, summary_json(s, runs, claims, series).dump(2) + "\n");
}

}  // namespace hyservo

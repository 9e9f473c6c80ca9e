#include "hyservo/scenario/scenario.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "core/input_file.hpp"
#include "hyservo/control/bound.hpp"
#include "hyservo/core/hash.hpp"
#include "hyservo/engine/simulator.hpp"
#include "toml_reader.hpp"

namespace hyservo {

std::string_view default_scenario_text_impl() noexcept;  // generated at build time

namespace detail {
namespace {

// `name`: a plain file-name component, since it names results/<name>, montecarlo-<name> and
// <name>-tuned.toml, so that no path from a (shared, downloaded) file leaves the output folder.
void read_name(Reader& top, Scenario& s) {
  s.name = top.string("name", std::nullopt);
  const bool plain = !s.name.empty() && s.name.size() <= 100 && s.name.front() != '.' &&
                     std::all_of(s.name.begin(), s.name.end(), [](char c) {
                       return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                              (c >= '0' && c <= '9') || c == '.' || c == '_' || c == '-';
                     });
  if (!plain) {
    top.fail_at(top.node("name")->source(), "name",
                " = \"" + s.name +
                    "\": expected a plain file-name component (1 to 100 of the letters, digits, "
                    "'.', '_', '-', not starting with '.'): it names the results folder");
  }
}

// [plant.size_flow_gain]: k_g sized so that the bound (13) holds with equality.
void read_flow_gain_sizing(Reader& plant, Scenario& s, const std::string& file) {
  const toml::table* sz = plant.table("size_flow_gain", false);
  if (!sz) return;
  Reader r(*sz, "plant.size_flow_gain", file);
  FlowGainSizing g;
  g.table_flow_gain_m3_per_s_V = s.true_parameters.flow_gain_m3_per_s_V;
  g.u_sat_V = r.number("u_sat_V", positive("V"));
  g.gamma1_V = r.number("gamma1_V", Bounds{0.0, g.u_sat_V, true, "V (below u_sat_V)"});
  if (!(g.gamma1_V < g.u_sat_V)) {
    r.fail_at(r.node("gamma1_V")->source(), "gamma1_V",
              " = " + fmt_number(g.gamma1_V) + ": expected < u_sat_V = " + fmt_number(g.u_sat_V) +
                  " V, else (13) cannot hold for any k_g");
  }
  g.horizon_s = r.number("horizon_s", positive("s"));
  g.sample_period_s = r.number("sample_period_s", positive("s"));
  if (g.horizon_s / g.sample_period_s > 1e7) {
    r.fail_at(r.node("sample_period_s")->source(), "sample_period_s",
              " = " + fmt_number(g.sample_period_s) +
                  ": too fine for horizon_s = " + fmt_number(g.horizon_s) +
                  ", expected at most 1e7 samples (horizon_s / sample_period_s)");
  }
  const toml::table* tt = r.table("trajectory", true);
  Reader tr(*tt, "plant.size_flow_gain.trajectory", file);
  g.trajectory = read_trajectory(tr);
  r.finish();
  try {
    g.sized_flow_gain_m3_per_s_V = flow_gain_for_bound(s.true_parameters, g.trajectory, g.horizon_s,
                                                       g.sample_period_s, g.u_sat_V, g.gamma1_V);
  } catch (const std::invalid_argument& e) {
    r.fail_table(std::string(": ") + e.what());
  }
  s.true_parameters.flow_gain_m3_per_s_V = g.sized_flow_gain_m3_per_s_V;
  s.flow_gain_sizing = g;
}

// [plant] (the model and its parameters) and [nominal] (defaults to the true plant).
void read_plant(Reader& top, Scenario& s, const std::string& file) {
  const toml::table* plant_t = top.table("plant", true);
  Reader plant(*plant_t, "plant", file);
  s.plant_model = plant.string("model", std::string("linear"));
  const PlantSpec* model = Registry::instance().plant(s.plant_model);
  if (!model) {
    const std::vector<std::string> known = Registry::instance().plant_names();
    const std::string near = nearest_name(s.plant_model, known);
    std::string list;
    for (const auto& n : known) list += (list.empty() ? "\"" : ", \"") + n + "\"";
    plant.fail_at(plant.node("model")->source(), "model",
                  " = \"" + s.plant_model + "\": unknown plant model" +
                      (near.empty() ? "" : "; did you mean '" + near + "'?") +
                      " (registered: " + list + ")");
  }
  read_plant_values(plant, s.true_parameters, false);
  read_fields(plant, model->fields, s.plant_fields, false);
  read_actuator_options(plant, file, *model, s.actuator);
  read_flow_gain_sizing(plant, s, file);
  plant.finish();

  // [nominal]: defaults to the true plant; any key given overrides.
  s.nominal_parameters = s.true_parameters;
  if (const toml::table* nom = top.table("nominal", false)) {
    Reader r(*nom, "nominal", file);
    read_plant_values(r, s.nominal_parameters, true);
    r.finish();
  }
}

// [simulation] with its [simulation.initial], then [metrics] and [sensors] (both optional).
void read_simulation(Reader& top, Scenario& s, const std::string& file) {
  Reader r(*top.table("simulation", true), "simulation", file);
  SimulationConfig& c = s.simulation;
  read_struct(r, c, kSimulationFields, false);
  if (c.horizon_s / c.period_s > 1e9) {
    r.fail_at(r.node("horizon_s")->source(), "horizon_s",
              " = " + fmt_number(c.horizon_s) +
                  ": too long, expected at most 1e9 controller periods (horizon_s / period_s)");
  }
  if (const toml::table* it = r.table("initial", false)) {
    Reader ri(*it, "simulation.initial", file);
    read_struct(ri, c.initial, kInitialStateFields, false);
    const double span = s.true_parameters.supply_pressure_Pa - s.true_parameters.return_pressure_Pa;
    if (!(std::abs(c.initial.pL_Pa) < span)) {
      const std::string what = " = " + fmt_number(c.initial.pL_Pa) +
                               ": expected |P_L| < P_s - P_r = " + fmt_number(span) +
                               " Pa (plant.supply_pressure_Pa - return_pressure_Pa)";
      if (const toml::node* n = ri.node("load_pressure_Pa")) {
        ri.fail_at(n->source(), "load_pressure_Pa", what);
      }
      ri.fail_table(": load_pressure_Pa" + what);
    }
    ri.finish();
  }
  r.finish();

  // [metrics]: optional; the windows of the windowed metrics.
  if (const toml::table* mt = top.table("metrics", false)) {
    Reader rm(*mt, "metrics", file);
    read_struct(rm, s.simulation.windows, kMetricWindowFields, false);
    rm.finish();
  }

  // [sensors]: optional; absent means the controller measures the state exactly.
  if (const toml::table* st = top.table("sensors", false)) {
    Reader rs(*st, "sensors", file);
    read_struct(rs, s.simulation.sensors, kSensorFields, false);
    rs.finish();
  }
}

// [controllers]: every registered controller's table, in registration order; an unknown table
// is refused with the nearest name and how plugins come in.
void read_controllers(Reader& top, Scenario& s, const std::string& file) {
  const toml::table* ct = top.table("controllers", true);
  Reader r(*ct, "controllers", file);
  ControllerOptions options;
  read_struct(r, options, kControllerOptionFields, false);
  if (options.volt_gains_follow_flow_gain) {
    if (!s.flow_gain_sizing) {
      r.fail_at(r.node("volt_gains_follow_flow_gain")->source(), "volt_gains_follow_flow_gain",
                " = true: needs [plant.size_flow_gain] (the factor is k_g,table / k_g,sized)");
    }
    s.volt_gain_scale = s.flow_gain_sizing->table_flow_gain_m3_per_s_V /
                        s.flow_gain_sizing->sized_flow_gain_m3_per_s_V;
  }
  const ControllerContext context = controller_context(s);
  for (const ControllerSpec* spec : Registry::instance().controllers()) {
    if (!r.has(spec->name)) continue;
    Reader g(*r.table(spec->name, false), "controllers." + spec->name, file);
    s.controller_setups.push_back(read_controller(g, *spec, context, s.volt_gain_scale));
    s.controllers.push_back(spec->name);
  }
  // A table for a controller nobody registered: say so, and how plugins come in.
  for (const auto& [k, v] : *ct) {
    const std::string key(k.str());
    if (!v.is_table() || Registry::instance().controller(key)) continue;
    const std::string near = nearest_name(key, known_controllers());
    std::string list;
    for (const auto& n : known_controllers()) list += (list.empty() ? "" : ", ") + n;
    std::string what = ": unknown controller";
    if (!near.empty()) what.append("; did you mean '").append(near).append("'?");
    what.append(" (registered: ").append(list);
    what.append("; a controller from a plugin needs --plugin PATH.so on the command line)");
    r.fail_at(k.source(), key, what);
  }
  r.finish(known_controllers());
  if (s.controllers.empty()) {
    std::string list;
    for (const auto& n : known_controllers())
      list += (list.empty() ? "[" : ", [") + ("controllers." + n + "]");
    r.fail_table(": defines no controller (expected one of " + list + ")");
  }
}

Scenario parse_table(const toml::table& root, const std::string& file) {
  Scenario s;
  s.source = file;
  Reader top(root, "", file);
  read_name(top, s);
  s.description = top.string("description", std::string());
  s.reproduces_paper = top.boolean("reproduces_paper", false);
  s.judged_claims = top.strings("judged_claims", {"1", "2", "3", "4", "5a", "5b"});

  read_plant(top, s, file);
  read_simulation(top, s, file);

  // [trajectory]
  {
    Reader r(*top.table("trajectory", true), "trajectory", file);
    s.trajectory = read_trajectory(r);
    if (const auto* sampled = std::get_if<SampledTrajectory>(&s.trajectory)) {
      if (sampled->end_s() < s.simulation.horizon_s) {
        const char* key = r.has("file") ? "file" : "x_m";
        r.fail_at(r.node(key)->source(), key,
                  ": the samples end at " + fmt_number(sampled->end_s()) +
                      " s, before simulation.horizon_s = " + fmt_number(s.simulation.horizon_s) +
                      " s");
      }
    }
  }

  // [[disturbance]]: an array of tables, summed; absent means f = 0.
  if (const toml::node* d = top.node("disturbance")) {
    const toml::array* arr = d->as_array();
    if (!arr || !arr->is_array_of_tables()) {
      top.fail_at(d->source(), "disturbance", ": expected an array of tables [[disturbance]]");
    }
    std::vector<DisturbanceComponent> comps;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      Reader r(*arr->get(i)->as_table(), "disturbance[" + std::to_string(i) + "]", file);
      comps.push_back(read_disturbance(r));
    }
    s.disturbance = Disturbance(std::move(comps));
  }

  read_controllers(top, s, file);

  // [uncertainty]: the set Monte Carlo samples are drawn from.
  if (const toml::table* ut = top.table("uncertainty", false)) {
    s.uncertainty = read_uncertainty(*ut, s, file);
  }

  top.finish();
  try {
    s.true_parameters.validate();
    s.nominal_parameters.validate();
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(file + ": " + e.what());
  }
  return s;
}

}  // namespace
}  // namespace detail

Scenario parse_scenario(std::string_view text, const std::string& source_name,
                        const std::vector<ScenarioOverride>& overrides) {
  toml::table root = detail::parse_document(text, source_name);
  Fnv1a digest;
  auto hash = [&](std::string_view part) { digest.add(part).add_byte(0xffU); };  // a separator
  hash(text);
  for (const ScenarioOverride& o : overrides) {
    detail::apply_override(root, o, source_name);
    hash(o.key);
    hash(o.value);
  }
  Scenario s = detail::parse_table(root, source_name);
  try {
    check_substeps(make_plant(s), s.simulation);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(source_name + ": " + e.what());
  }
  s.digest = digest.value();
  s.overrides = overrides;
  return s;
}

Scenario parse_scenario(std::string_view text, const std::string& source_name) {
  return parse_scenario(text, source_name, {});
}

bool read_input_file(const std::filesystem::path& path, std::string& text, std::string& why,
                     std::size_t limit, const std::string& noun) {
  text.clear();
  const std::unique_ptr<detail::CappedFileBuffer> in =
      detail::CappedFileBuffer::open(path, limit, noun, "cannot open " + noun, why);
  if (!in) return false;
  // A regular file's size known up front: the text allocated once (appending chunks doubles the
  // string, which holds the old and the new buffer at once). Endless or special files
  // (/dev/zero, a pipe) have no size and grow, up to the limit.
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::is_regular_file(path, ec)
                                  ? std::filesystem::file_size(path, ec)
                                  : static_cast<std::uintmax_t>(-1);
  if (!ec && size <= limit) text.reserve(static_cast<std::size_t>(size));
  std::array<char, std::size_t{1} << 16> chunk{};
  for (std::streamsize n = 0; (n = in->sgetn(chunk.data(), chunk.size())) > 0;) {
    text.append(chunk.data(), static_cast<std::size_t>(n));
  }
  if (in->capped() || in->interrupted()) {
    why = in->interrupted() ? "interrupted while waiting for its contents"
                            : detail::larger_than(limit);
    text.clear();
    return false;
  }
  return true;
}

Scenario load_scenario(const std::filesystem::path& path,
                       const std::vector<ScenarioOverride>& overrides) {
  std::string text, why;
  if (!read_input_file(path, text, why)) throw ScenarioError(path.string() + ": " + why);
  return parse_scenario(text, path.string(), overrides);
}

Scenario load_scenario(const std::filesystem::path& path) {
  return load_scenario(path, {});
}

std::string toml_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::fabs(v) < 1e15) return std::to_string(std::llround(v));
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

ScenarioOverride parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw ScenarioError("override '" + text + "': expected KEY=VALUE (e.g. plant.mass_kg=36.0)");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::string_view default_scenario_text() noexcept {
  return default_scenario_text_impl();
}

Scenario default_scenario() {
  return parse_scenario(default_scenario_text(), "<built-in consistent-case1>");
}

}  // namespace hyservo
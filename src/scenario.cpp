#include "hyservo/scenario.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "hyservo/bound.hpp"

namespace hyservo {

std::string_view default_scenario_text_impl() noexcept;  // generated at build time

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kMaxSeed = std::numeric_limits<std::int64_t>::max();

std::string fmt_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

/// The value of a node as written, with its TOML type, for messages.
std::string describe(const toml::node& n) {
  if (auto v = n.value_exact<std::string>()) return "\"" + *v + "\" (a string)";
  if (auto v = n.value_exact<bool>()) return std::string(*v ? "true" : "false") + " (a boolean)";
  if (auto v = n.value_exact<int64_t>()) return std::to_string(*v) + " (an integer)";
  if (auto v = n.value_exact<double>()) return fmt_number(*v) + " (a float)";
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  return "a date or time";
}

/// A numeric range with its unit, for checks and messages.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;  // lo excluded
  const char* unit = "";
  std::string describe() const {
    std::string s;
    if (lo > -kInf && hi < kInf) {
      s = std::string(lo_open ? "(" : "[") + fmt_number(lo) + ", " + fmt_number(hi) + "]";
    } else if (lo > -kInf) {
      s = std::string(lo_open ? "> " : ">= ") + fmt_number(lo);
    } else {
      s = "any finite number";
    }
    if (*unit) s += std::string(" ") + unit;
    return s;
  }
  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  }
};

const Range kPositive{0.0, kInf, true};
Range positive(const char* unit) {
  return Range{0.0, kInf, true, unit};
}
Range non_negative(const char* unit) {
  return Range{0.0, kInf, false, unit};
}

/// Reads one TOML table, remembering which keys were used so that the rest can be rejected.
class Reader {
 public:
  Reader(const toml::table& table, std::string path, const std::string& file)
      : table_(table), path_(std::move(path)), file_(file) {}

  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  [[noreturn]] void fail_at(const toml::source_region& where, std::string_view key,
                            const std::string& what) const {
    std::ostringstream os;
    os << file_;
    if (where.begin.line > 0) os << ":" << where.begin.line << ":" << where.begin.column;
    os << ": " << key_path(key) << what;
    throw ScenarioError(os.str());
  }
  [[noreturn]] void fail_table(const std::string& what) const {
    std::ostringstream os;
    os << file_;
    if (table_.source().begin.line > 0) {
      os << ":" << table_.source().begin.line << ":" << table_.source().begin.column;
    }
    os << ": " << (path_.empty() ? std::string("top level") : "[" + path_ + "]") << what;
    throw ScenarioError(os.str());
  }

  const toml::node* node(std::string_view key) {
    used_.insert(std::string(key));
    return table_.get(key);
  }

  bool has(std::string_view key) const { return table_.contains(key); }

  /// A required key is missing: if an unread key is spelt nearly like it, that is the likelier
  /// mistake, so report it as unknown with the suggestion.
  [[noreturn]] void fail_missing(std::string_view key, const std::string& expected) const {
    for (const auto& [k, v] : table_) {
      const std::string other(k.str());
      if (!used_.count(other) && edit_distance(other, key) <= 2) {
        fail_at(k.source(), other, ": unknown key; did you mean '" + std::string(key) + "'?");
      }
    }
    fail_table(": required key '" + std::string(key) + "' is missing" + expected);
  }

  double number(std::string_view key, const Range& range, std::optional<double> def = {}) {
    const toml::node* n = node(key);
    if (!n) {
      if (def) return *def;
      fail_missing(key, " (expected " + range.describe() + ")");
    }
    const std::optional<double> v = n->value<double>();
    if (!v || !(n->is_floating_point() || n->is_integer())) {
      fail_at(n->source(), key, " = " + describe(*n) + ": expected a number, " + range.describe());
    }
    if (!range.contains(*v)) {
      fail_at(n->source(), key,
              " = " + fmt_number(*v) + ": out of range, expected " + range.describe());
    }
    return *v;
  }

  int integer(std::string_view key, long lo, long hi, long def) {
    const toml::node* n = node(key);
    if (!n) return static_cast<int>(def);
    const auto v = n->value_exact<int64_t>();
    if (!v) {
      fail_at(n->source(), key, " = " + describe(*n) + ": expected an integer");
    }
    if (*v < lo || *v > hi) {
      fail_at(n->source(), key,
              " = " + std::to_string(*v) + ": out of range, expected an integer in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return static_cast<int>(*v);
  }

  std::int64_t integer64(std::string_view key, std::int64_t lo, std::int64_t hi, std::int64_t def) {
    const toml::node* n = node(key);
    if (!n) return def;
    const auto v = n->value_exact<int64_t>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected an integer");
    if (*v < lo || *v > hi) {
      fail_at(n->source(), key,
              " = " + std::to_string(*v) + ": out of range, expected an integer in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return *v;
  }

  bool boolean(std::string_view key, bool def) {
    const toml::node* n = node(key);
    if (!n) return def;
    const auto v = n->value_exact<bool>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected true or false");
    return *v;
  }

  std::string string(std::string_view key, std::optional<std::string> def,
                     const std::vector<std::string>& allowed = {}) {
    const toml::node* n = node(key);
    if (!n) {
      if (def) return *def;
      fail_missing(key, "");
    }
    const auto v = n->value_exact<std::string>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected a string");
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), *v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      fail_at(n->source(), key, " = \"" + *v + "\": expected one of " + list);
    }
    return *v;
  }

  const toml::table* table(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
      if (required) fail_table(": required table [" + key_path(key) + "] is missing");
      return nullptr;
    }
    if (!n->is_table()) fail_at(n->source(), key, ": expected a table");
    return n->as_table();
  }

  /// Rejects every key that was not read, suggesting the nearest known one.
  void finish(const std::vector<std::string>& also_known = {}) const {
    for (const auto& [k, v] : table_) {
      const std::string key(k.str());
      if (used_.count(key)) continue;
      std::string best;
      std::size_t best_d = 1000;
      std::vector<std::string> known(used_.begin(), used_.end());
      known.insert(known.end(), also_known.begin(), also_known.end());
      for (const auto& cand : known) {
        const std::size_t d = edit_distance(key, cand);
        if (d < best_d) {
          best_d = d;
          best = cand;
        }
      }
      std::string hint;
      if (!best.empty() && best_d <= std::max<std::size_t>(2, key.size() / 3)) {
        hint = "; did you mean '" + best + "'?";
      }
      fail_at(k.source(), key, ": unknown key" + hint);
    }
  }

 private:
  const toml::table& table_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

void read_plant_values(Reader& r, PlantParameters& p, bool all_optional) {
  auto num = [&](std::string_view key, const Range& range, double current, bool required) {
    return r.number(key, range,
                    (all_optional || !required) ? std::optional<double>(current) : std::nullopt);
  };
  p.mass_kg = num("mass_kg", positive("kg"), p.mass_kg, true);
  p.viscous_friction_N_s_per_m =
      num("viscous_friction_N_s_per_m", non_negative("N*s/m"), p.viscous_friction_N_s_per_m, true);
  p.area_m2 = num("area_m2", positive("m^2"), p.area_m2, true);
  p.total_volume_m3 = num("total_volume_m3", positive("m^3"), p.total_volume_m3, true);
  p.bulk_modulus_Pa = num("bulk_modulus_Pa", positive("Pa"), p.bulk_modulus_Pa, true);
  p.flow_gain_m3_per_s_V =
      num("flow_gain_m3_per_s_V", positive("m^3/(s*V)"), p.flow_gain_m3_per_s_V, true);
  p.leakage_m5_per_N_s =
      num("leakage_m5_per_N_s", non_negative("m^5/(N*s)"), p.leakage_m5_per_N_s, true);
  p.supply_pressure_Pa = num("supply_pressure_Pa", positive("Pa"), p.supply_pressure_Pa, false);
  p.return_pressure_Pa = num("return_pressure_Pa", non_negative("Pa"), p.return_pressure_Pa, false);
  if (!(p.return_pressure_Pa < p.supply_pressure_Pa)) {
    const toml::node* n = r.node("return_pressure_Pa");
    const toml::source_region where = n ? n->source() : toml::source_region{};
    r.fail_at(where, "return_pressure_Pa",
              " = " + fmt_number(p.return_pressure_Pa) +
                  ": expected < supply_pressure_Pa = " + fmt_number(p.supply_pressure_Pa) + " Pa");
  }
}

Trajectory read_trajectory(Reader& r) {
  const std::string type =
      r.string("type", std::nullopt, {"sine_ramp", "point_to_point", "sine", "constant"});
  Trajectory t;
  if (type == "sine_ramp") {
    SineRampTrajectory s;
    s.amplitude_m = r.number("amplitude_m", non_negative("m"));
    s.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    s.ramp_rate_per_s2 = r.number("ramp_rate_per_s2", non_negative("1/s^2"));
    t = s;
  } else if (type == "point_to_point") {
    PointToPointTrajectory s;
    s.amplitude_m = r.number("amplitude_m", Range{-kInf, kInf, false, "m"});
    s.move_time_s = r.number("move_time_s", positive("s"));
    s.dwell_time_s = r.number("dwell_time_s", non_negative("s"));
    t = s;
  } else if (type == "sine") {
    SineTrajectory s;
    s.amplitude_m = r.number("amplitude_m", Range{-kInf, kInf, false, "m"});
    s.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    s.phase_rad = r.number("phase_rad", Range{-kInf, kInf, false, "rad"}, 0.0);
    s.offset_m = r.number("offset_m", Range{-kInf, kInf, false, "m"}, 0.0);
    t = s;
  } else {
    t = ConstantTrajectory{r.number("position_m", Range{-kInf, kInf, false, "m"})};
  }
  r.finish();
  return t;
}

DisturbanceComponent read_disturbance(Reader& r) {
  const std::string type = r.string("type", std::nullopt, {"window_sine", "constant"});
  DisturbanceComponent c;
  if (type == "window_sine") {
    WindowSineDisturbance d;
    d.amplitude_N = r.number("amplitude_N", Range{-kInf, kInf, false, "N"});
    d.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    d.start_s = r.number("start_s", non_negative("s"));
    d.end_s = r.number("end_s", Range{d.start_s, kInf, true, "s (after start_s)"});
    c = d;
  } else {
    ConstantDisturbance d;
    d.value_N = r.number("value_N", Range{-kInf, kInf, false, "N"});
    d.start_s = r.number("start_s", non_negative("s"), 0.0);
    c = d;
  }
  r.finish();
  return c;
}

// [lo, hi] with lo <= hi, both in `range`.
Interval read_interval(Reader& r, std::string_view key, const Range& range) {
  const toml::node* n = r.node(key);
  const std::string expected = ": expected [low, high] with low <= high, each " + range.describe();
  if (!n) r.fail_missing(key, expected);
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2 || !(*a)[0].is_number() || !(*a)[1].is_number()) {
    r.fail_at(n->source(), key, " = " + describe(*n) + expected);
  }
  const Interval v{*(*a)[0].value<double>(), *(*a)[1].value<double>()};
  if (!(range.contains(v.low) && range.contains(v.high) && v.low <= v.high)) {
    r.fail_at(n->source(), key,
              " = [" + fmt_number(v.low) + ", " + fmt_number(v.high) + "]" + expected);
  }
  return v;
}

UncertaintySet read_uncertainty(const toml::table& t, const Scenario& s, const std::string& file) {
  Reader r(t, "uncertainty", file);
  UncertaintySet u;
  u.seed = static_cast<std::uint64_t>(r.integer64("seed", 0, kMaxSeed, 1));
  u.samples = static_cast<long>(r.integer64("samples", 1, 100000000, 100));
  if (const toml::table* pt = r.table("plant", false)) {
    Reader p(*pt, "uncertainty.plant", file);
    for (const PlantParameterField& field : kPlantParameterFields) {
      const std::string key = field.name;
      const toml::node* n = p.node(key);
      if (!n) continue;
      ParameterSpread sp;
      sp.key = key;
      if (n->is_number()) {
        // A relative half-width h: the value times a factor in [1 - h, 1 + h].
        const double h = p.number(key, Range{0.0, 1.0, false, "(relative half-width, < 1)"});
        if (!(h < 1.0)) {
          p.fail_at(n->source(), key,
                    " = " + fmt_number(h) + ": expected a relative half-width in [0, 1)");
        }
        sp.low = 1.0 - h;
        sp.high = 1.0 + h;
      } else {
        const Interval v = read_interval(p, key, Range{0.0, kInf, false, "(same unit as [plant])"});
        sp.low = v.low;
        sp.high = v.high;
        sp.relative = false;
        if (key != "viscous_friction_N_s_per_m" && key != "leakage_m5_per_N_s" &&
            key != "return_pressure_Pa" && !(v.low > 0.0)) {
          p.fail_at(n->source(), key,
                    " = [" + fmt_number(v.low) + ", " + fmt_number(v.high) +
                        "]: expected low > 0 (the parameter must stay positive)");
        }
      }
      u.plant.push_back(sp);
    }
    p.finish();
    // The drawn plant must stay physical: return pressure below supply whatever the draw.
    auto bound = [&](std::string_view key, bool upper) {
      const double v = s.true_parameters.*plant_parameter(key);
      for (const ParameterSpread& sp : u.plant) {
        if (sp.key == key) {
          const double e = upper ? sp.high : sp.low;
          return sp.relative ? v * e : e;
        }
      }
      return v;
    };
    if (!(bound("return_pressure_Pa", true) < bound("supply_pressure_Pa", false))) {
      p.fail_table(
          ": the ranges of return_pressure_Pa and supply_pressure_Pa overlap; expected every "
          "draw to keep return_pressure_Pa < supply_pressure_Pa");
    }
  }
  if (const toml::table* dt = r.table("disturbance", false)) {
    Reader d(*dt, "uncertainty.disturbance", file);
    if (d.has("amplitude_scale")) {
      u.disturbance.amplitude_scale =
          read_interval(d, "amplitude_scale", Range{-kInf, kInf, false, "(factor)"});
    }
    if (d.has("frequency_scale")) {
      u.disturbance.frequency_scale =
          read_interval(d, "frequency_scale", Range{0.0, kInf, true, "(factor)"});
    }
    if (d.has("start_shift_s")) {
      u.disturbance.start_shift_s =
          read_interval(d, "start_shift_s", Range{-kInf, kInf, false, "s"});
      double earliest = kInf;
      for (const auto& c : s.disturbance.components()) {
        earliest = std::min(earliest, std::visit([](const auto& x) { return x.start_s; }, c));
      }
      if (earliest < kInf && earliest + u.disturbance.start_shift_s->low < 0.0) {
        d.fail_at(d.node("start_shift_s")->source(), "start_shift_s",
                  " = [" + fmt_number(u.disturbance.start_shift_s->low) + ", " +
                      fmt_number(u.disturbance.start_shift_s->high) +
                      "]: would start a disturbance before t = 0 (earliest start_s = " +
                      fmt_number(earliest) + " s); expected low >= " + fmt_number(-earliest));
      }
    }
    d.finish();
  }
  r.finish();
  return u;
}

Scenario parse_table(const toml::table& root, const std::string& file) {
  Scenario s;
  s.source = file;
  Reader top(root, "", file);
  s.name = top.string("name", std::nullopt);
  s.description = top.string("description", std::string());

  // [plant]
  const toml::table* plant_t = top.table("plant", true);
  Reader plant(*plant_t, "plant", file);
  s.plant_model = plant.string("model", std::string("linear"), {"linear", "orifice"});
  read_plant_values(plant, s.true_parameters, false);
  if (const toml::table* sz = plant.table("size_flow_gain", false)) {
    Reader r(*sz, "plant.size_flow_gain", file);
    FlowGainSizing g;
    g.table_flow_gain_m3_per_s_V = s.true_parameters.flow_gain_m3_per_s_V;
    g.u_sat_V = r.number("u_sat_V", positive("V"));
    g.gamma1_V = r.number("gamma1_V", Range{0.0, g.u_sat_V, true, "V (below u_sat_V)"});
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
      g.sized_flow_gain_m3_per_s_V = flow_gain_for_bound(
          s.true_parameters, g.trajectory, g.horizon_s, g.sample_period_s, g.u_sat_V, g.gamma1_V);
    } catch (const std::invalid_argument& e) {
      r.fail_table(std::string(": ") + e.what());
    }
    s.true_parameters.flow_gain_m3_per_s_V = g.sized_flow_gain_m3_per_s_V;
    s.flow_gain_sizing = g;
  }
  plant.finish();

  // [nominal]: defaults to the true plant; any key given overrides.
  s.nominal_parameters = s.true_parameters;
  if (const toml::table* nom = top.table("nominal", false)) {
    Reader r(*nom, "nominal", file);
    read_plant_values(r, s.nominal_parameters, true);
    r.finish();
  }

  // [simulation]
  {
    Reader r(*top.table("simulation", true), "simulation", file);
    SimulationConfig& c = s.simulation;
    c.period_s = r.number("period_s", Range{0.0, 1.0, true, "s"});
    c.horizon_s = r.number("horizon_s", Range{0.0, 1e7, true, "s"});
    if (c.horizon_s / c.period_s > 1e9) {
      r.fail_at(r.node("horizon_s")->source(), "horizon_s",
                " = " + fmt_number(c.horizon_s) +
                    ": too long, expected at most 1e9 controller periods (horizon_s / period_s)");
    }
    c.substeps = r.integer("substeps", 0, 10000, 0);
    c.u_sat_V = r.number("u_sat_V", positive("V"));
    const std::string acc =
        r.string("acceleration", std::string("true"), {"true", "from_pressure"});
    c.acceleration = acc == "true" ? AccelerationMeasurement::true_state
                                   : AccelerationMeasurement::from_pressure;
    r.finish();
  }

  // [sensors]: optional; absent means the controller measures the state exactly.
  if (const toml::table* st = top.table("sensors", false)) {
    Reader r(*st, "sensors", file);
    SensorModel& m = s.simulation.sensors;
    m.position_resolution_m = r.number("position_resolution_m", non_negative("m"), 0.0);
    m.position_noise_m = r.number("position_noise_m", non_negative("m"), 0.0);
    m.velocity_noise_m_per_s = r.number("velocity_noise_m_per_s", non_negative("m/s"), 0.0);
    m.acceleration_noise_m_per_s2 =
        r.number("acceleration_noise_m_per_s2", non_negative("m/s^2"), 0.0);
    m.velocity_resolution_m_per_s =
        r.number("velocity_resolution_m_per_s", non_negative("m/s"), 0.0);
    m.acceleration_resolution_m_per_s2 =
        r.number("acceleration_resolution_m_per_s2", non_negative("m/s^2"), 0.0);
    m.seed = static_cast<std::uint64_t>(r.integer64("seed", 0, kMaxSeed, 1));
    r.finish();
  }

  // [trajectory]
  {
    Reader r(*top.table("trajectory", true), "trajectory", file);
    s.trajectory = read_trajectory(r);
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

  // [controllers]
  {
    const toml::table* ct = top.table("controllers", true);
    Reader r(*ct, "controllers", file);
    const bool follow = r.boolean("volt_gains_follow_flow_gain", false);
    if (follow) {
      if (!s.flow_gain_sizing) {
        r.fail_at(r.node("volt_gains_follow_flow_gain")->source(), "volt_gains_follow_flow_gain",
                  " = true: needs [plant.size_flow_gain] (the factor is k_g,table / k_g,sized)");
      }
      s.volt_gain_scale = s.flow_gain_sizing->table_flow_gain_m3_per_s_V /
                          s.flow_gain_sizing->sized_flow_gain_m3_per_s_V;
    }
    for (const std::string& name : known_controllers()) {
      if (!r.has(name)) continue;
      if (name == "srise") {
        Reader g(*r.table("srise", false), "controllers.srise", file);
        SriseGains sg;
        sg.k1 = g.number("k1", positive("1/s"));
        sg.k2 = g.number("k2", positive("1/s"));
        sg.k3 = g.number("k3", positive("1/s"));
        sg.kr1 = g.number("kr1", kPositive) * s.volt_gain_scale;
        sg.kr2 = g.number("kr2", positive("1/s"));
        sg.beta = g.number("beta", kPositive) * s.volt_gain_scale;
        sg.gamma1 = g.number("gamma1", positive("V"));
        if (sg.gamma1 > s.simulation.u_sat_V) {
          g.fail_at(g.node("gamma1")->source(), "gamma1",
                    " = " + fmt_number(sg.gamma1) +
                        ": expected <= simulation.u_sat_V = " + fmt_number(s.simulation.u_sat_V) +
                        " V (|u_s| <= gamma1 is the bound (13))");
        }
        g.finish();
        s.srise = sg;
      } else if (name == "rise") {
        Reader g(*r.table("rise", false), "controllers.rise", file);
        RiseGains rg;
        rg.k1 = g.number("k1", positive("1/s"));
        rg.k2 = g.number("k2", positive("1/s"));
        rg.k3 = g.number("k3", positive("1/s"));
        rg.kr1 = g.number("kr1", kPositive) * s.volt_gain_scale;
        rg.beta = g.number("beta", kPositive) * s.volt_gain_scale;
        g.finish();
        s.rise = rg;
      } else if (name == "pid") {
        Reader g(*r.table("pid", false), "controllers.pid", file);
        PidGains pg;
        pg.kp = g.number("kp", positive("V/m"));
        pg.ki = g.number("ki", non_negative("V/(m*s)"), 0.0);
        pg.kd = g.number("kd", non_negative("V*s/m"), 0.0);
        if (pg.ki > 0.0) pg.tracking_time_s = g.number("tracking_time_s", positive("s"));
        pg.u_limit_V = s.simulation.u_sat_V;
        g.finish();
        s.pid = pg;
      }
      s.controllers.push_back(name);
    }
    r.finish(known_controllers());
    if (s.controllers.empty())
      r.fail_table(
          ": defines no controller (expected [controllers.srise], [controllers.rise] or "
          "[controllers.pid])");
  }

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

namespace {

toml::table parse_document(std::string_view text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw ScenarioError(os.str());
  }
}

// Sets the dotted key `o.key` to the TOML value `o.value`, creating tables on the way.
void apply_override(toml::table& root, const ScenarioOverride& o, const std::string& source) {
  const std::string where = source + ": override " + o.key + "=" + o.value;
  toml::table value_doc;
  try {
    value_doc = toml::parse("v = " + o.value);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(where + ": the value is not a TOML value (" + std::string(e.description()) +
                        "); strings need quotes");
  }
  std::vector<std::string> parts;
  std::stringstream ks(o.key);
  for (std::string part; std::getline(ks, part, '.');) {
    if (part.empty()) throw ScenarioError(where + ": empty part in the key");
    parts.push_back(part);
  }
  if (parts.empty()) throw ScenarioError(where + ": no key");
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw ScenarioError(where + ": '" + parts[i] + "' is not a table");
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), *value_doc.get("v"));
}

}  // namespace

Scenario parse_scenario(std::string_view text, const std::string& source_name,
                        const std::vector<ScenarioOverride>& overrides) {
  toml::table root = parse_document(text, source_name);
  std::uint64_t digest = 14695981039346656037ULL;  // FNV-1a, 64 bit
  auto hash = [&](std::string_view part) {
    for (const char c : part) {
      digest = (digest ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
    }
    digest = (digest ^ 0xffU) * 1099511628211ULL;  // separator
  };
  hash(text);
  for (const ScenarioOverride& o : overrides) {
    apply_override(root, o, source_name);
    hash(o.key);
    hash(o.value);
  }
  Scenario s = parse_table(root, source_name);
  s.digest = digest;
  return s;
}

Scenario parse_scenario(std::string_view text, const std::string& source_name) {
  return parse_scenario(text, source_name, {});
}

Scenario load_scenario(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path.string() + ": cannot open scenario file");
  std::ostringstream buf;
  buf << in.rdbuf();
  return parse_scenario(buf.str(), path.string());
}

std::string_view default_scenario_text() noexcept {
  return default_scenario_text_impl();
}

Scenario default_scenario() {
  return parse_scenario(default_scenario_text(), "<built-in consistent-case1>");
}

PlantModel make_plant(const Scenario& s) {
  if (s.plant_model == "orifice") return OrificeValvePlant(s.true_parameters);
  return LinearValvePlant(s.true_parameters);
}

Theta nominal_theta(const Scenario& s) noexcept {
  return theta_from(s.nominal_parameters);
}

std::vector<std::string> known_controllers() {
  return {"srise", "rise", "pid"};
}

std::unique_ptr<Controller> make_controller(const Scenario& s, std::string_view name) {
  const Theta th = nominal_theta(s);
  if (name == "srise" && s.srise) {
    return std::make_unique<SriseController>(th, *s.srise, s.simulation.period_s);
  }
  if (name == "rise" && s.rise) {
    return std::make_unique<RiseController>(th, *s.rise, s.simulation.period_s);
  }
  if (name == "pid" && s.pid) {
    return std::make_unique<PidController>(th, *s.pid, s.simulation.period_s);
  }
  throw ScenarioError(s.source + ": controller '" + std::string(name) +
                      "' is not defined in this scenario (it defines: " +
                      [&] {
                        std::string l;
                        for (const auto& c : s.controllers) l += (l.empty() ? "" : ", ") + c;
                        return l;
                      }() +
                      ")");
}

}  // namespace hyservo

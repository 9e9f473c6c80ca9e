// The parts of a scenario file read table by table: the plant values, a controller's table,
// the trajectory, the disturbance components, and the [uncertainty] set.
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "toml_reader.hpp"

#include "hyservo/registry.hpp"

namespace hyservo::detail {

DisturbanceComponent read_disturbance(Reader& r) {
  const std::string type =
      r.string("type", std::nullopt, {"window_sine", "constant", "file", "samples"});
  DisturbanceComponent c;
  if (type == "file") {
    c = read_force_file(r);
  } else if (type == "samples") {
    c = read_force_samples(r);
  } else if (type == "window_sine") {
    WindowSineDisturbance d;
    d.amplitude_N = r.number("amplitude_N", Bounds{-kInf, kInf, false, "N"});
    d.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    d.start_s = r.number("start_s", non_negative("s"));
    d.end_s = r.number("end_s", Bounds{d.start_s, kInf, true, "s (after start_s)"});
    c = d;
  } else {
    ConstantDisturbance d;
    d.value_N = r.number("value_N", Bounds{-kInf, kInf, false, "N"});
    d.start_s = r.number("start_s", non_negative("s"), 0.0);
    c = d;
  }
  r.finish();
  return c;
}

// [lo, hi] with lo <= hi, both in `range`.
Interval read_interval(Reader& r, std::string_view key, const Bounds& range) {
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

std::vector<double> read_numbers(Reader& r, std::string_view key, const Bounds& range,
                                 std::optional<std::size_t> size) {
  const toml::node* n = r.node(key);
  if (!n) r.fail_missing(key, " (an array of numbers)");
  const toml::array* a = n->as_array();
  const std::string expected = ": expected an array of " +
                               (size ? std::to_string(*size) + " " : std::string()) +
                               "numbers, each " + range.describe();
  if (!a || a->empty() || (size && a->size() != *size))
    r.fail_at(n->source(), key, " = " + describe(*n) + expected);
  std::vector<double> out;
  for (const toml::node& e : *a) {
    const std::optional<double> v = e.value<double>();
    if (!v || !(e.is_floating_point() || e.is_integer()) || !range.contains(*v)) {
      r.fail_at(e.source(), key, ": element " + describe(e) + expected);
    }
    out.push_back(*v);
  }
  return out;
}

namespace {

// [uncertainty.plant]: each key of [plant] given, as a relative half-width or an interval.
std::vector<ParameterSpread> read_plant_spreads(Reader& p) {
  std::vector<ParameterSpread> spreads;
  for (const FieldInfo& field : plant_parameter_fields()) {
    const std::string key(field.name);
    const toml::node* n = p.node(key);
    if (!n) continue;
    ParameterSpread sp;
    sp.key = key;
    if (n->is_number()) {
      // A relative half-width h: the value times a factor in [1 - h, 1 + h].
      const double h = p.number(key, Bounds{0.0, 1.0, false, "(relative half-width, < 1)"});
      if (!(h < 1.0)) {
        p.fail_at(n->source(), key,
                  " = " + fmt_number(h) + ": expected a relative half-width in [0, 1)");
      }
      sp.low = 1.0 - h;
      sp.high = 1.0 + h;
    } else {
      const Interval v = read_interval(p, key, Bounds{0.0, kInf, false, "(same unit as [plant])"});
      sp.low = v.low;
      sp.high = v.high;
      sp.relative = false;
      if (!field.range.contains(v.low)) {
        p.fail_at(n->source(), key,
                  " = [" + fmt_number(v.low) + ", " + fmt_number(v.high) + "]: expected low " +
                      field.range.describe(field.unit) + " (the range of plant." + key + ")");
      }
    }
    spreads.push_back(sp);
  }
  return spreads;
}

// The drawn plant must stay physical: return pressure below supply whatever the draw.
void check_drawn_pressures(Reader& p, const Scenario& s,
                           const std::vector<ParameterSpread>& spreads) {
  auto bound = [&](std::string_view key, bool upper) {
    const double v = s.true_parameters.*plant_parameter(key);
    for (const ParameterSpread& sp : spreads) {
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

// [uncertainty.disturbance]: the family the window sine's amplitude, frequency and start are
// drawn from.
DisturbanceFamily read_disturbance_family(Reader& d, const Scenario& s) {
  DisturbanceFamily family;
  if (d.has("amplitude_scale")) {
    family.amplitude_scale =
        read_interval(d, "amplitude_scale", Bounds{-kInf, kInf, false, "(factor)"});
  }
  if (d.has("frequency_scale")) {
    family.frequency_scale =
        read_interval(d, "frequency_scale", Bounds{0.0, kInf, true, "(factor)"});
  }
  if (d.has("start_shift_s")) {
    family.start_shift_s = read_interval(d, "start_shift_s", Bounds{-kInf, kInf, false, "s"});
    double earliest = kInf;
    for (const auto& c : s.disturbance.components()) {
      earliest = std::min(earliest, std::visit([](const auto& x) { return x.start_s; }, c));
    }
    if (earliest < kInf && earliest + family.start_shift_s->low < 0.0) {
      d.fail_at(d.node("start_shift_s")->source(), "start_shift_s",
                " = [" + fmt_number(family.start_shift_s->low) + ", " +
                    fmt_number(family.start_shift_s->high) +
                    "]: would start a disturbance before t = 0 (earliest start_s = " +
                    fmt_number(earliest) + " s); expected low >= " + fmt_number(-earliest));
    }
  }
  return family;
}

}  // namespace

UncertaintySet read_uncertainty(const toml::table& t, const Scenario& s, const std::string& file) {
  Reader r(t, "uncertainty", file);
  UncertaintySet u;
  read_struct(r, u, kUncertaintyFields, false);
  if (const toml::table* pt = r.table("plant", false)) {
    Reader p(*pt, "uncertainty.plant", file);
    u.plant = read_plant_spreads(p);
    p.finish();
    check_drawn_pressures(p, s, u.plant);
  }
  if (const toml::table* dt = r.table("disturbance", false)) {
    Reader d(*dt, "uncertainty.disturbance", file);
    u.disturbance = read_disturbance_family(d, s);
    d.finish();
  }
  r.finish();
  return u;
}

void read_plant_values(Reader& r, PlantParameters& p, bool keep_current) {
  read_struct(r, p, kPlantParameterFields, keep_current);
  if (!(p.return_pressure_Pa < p.supply_pressure_Pa)) {
    const toml::node* n = r.node("return_pressure_Pa");
    const toml::source_region where = n ? n->source() : toml::source_region{};
    r.fail_at(where, "return_pressure_Pa",
              " = " + fmt_number(p.return_pressure_Pa) +
                  ": expected < supply_pressure_Pa = " + fmt_number(p.supply_pressure_Pa) + " Pa");
  }
}

void read_actuator_options(Reader& plant, const std::string& file, const PlantSpec& model,
                           ActuatorOptions& o) {
  const char* given = nullptr;
  if (const toml::table* t = plant.table("spool", false)) {
    Reader r(*t, "plant.spool", file);
    read_struct(r, o.spool, kSpoolFields, false);
    r.finish();
    given = "[plant.spool]";
  }
  if (const toml::table* t = plant.table("friction", false)) {
    Reader r(*t, "plant.friction", file);
    read_struct(r, o.friction, kFrictionFields, false);
    r.finish();
    given = "[plant.friction]";
  }
  if (const toml::table* t = plant.table("end_stops", false)) {
    Reader r(*t, "plant.end_stops", file);
    read_struct(r, o.end_stops, kEndStopFields, false);
    if (!(o.end_stops.min_position_m < o.end_stops.max_position_m)) {
      const toml::node* n = r.node("max_position_m");
      r.fail_at(n ? n->source() : toml::source_region{}, "max_position_m",
                " = " + fmt_number(o.end_stops.max_position_m) + ": expected > min_position_m = " +
                    fmt_number(o.end_stops.min_position_m) + " m");
    }
    r.finish();
    given = "[plant.end_stops]";
  }
  if (given != nullptr && !model.make_actuated) {
    plant.fail_table(
        std::string(": ") + given + " is not supported by plant model '" + model.name +
        "' (the valve options need a model that takes them: linear, orifice, single_rod)");
  }
}

// [controllers.<name>]: the spec's fields, the volt gains scaled, then the spec's own rules.
ControllerSetup read_controller(Reader& g, const ControllerSpec& spec,
                                const ControllerContext& context, double volt_gain_scale) {
  ControllerSetup setup{spec.name, {}};
  read_fields(g, spec.fields, setup.gains, false);
  const std::vector<double> written = setup.gains;
  for (std::size_t i = 0; i < spec.fields.size(); ++i) {
    if (spec.fields[i].volt_gain) setup.gains[i] *= volt_gain_scale;
  }
  if (spec.check) {
    if (const std::optional<FieldProblem> p = spec.check(context, setup.gains)) {
      // A check naming no field of its spec is the spec's bug.
      const std::optional<std::size_t> found = field_index(spec.fields, p->field);
      if (!found) {
        throw std::logic_error("controller '" + spec.name + "': its check names field '" +
                               p->field + "', which its field table does not have");
      }
      const std::size_t field = *found;
      const std::string& key = p->field;
      if (const toml::node* n = g.node(key)) {
        g.fail_at(n->source(), key, " = " + fmt_number(written[field]) + ": " + p->message);
      }
      g.fail_table(": key '" + key + "' is missing: " + p->message);
    }
  }
  g.finish();
  return setup;
}

}  // namespace hyservo::detail

namespace hyservo {

std::optional<ThetaBox> uncertainty_theta_box(const Scenario& s) {
  if (!s.uncertainty || s.uncertainty->plant.empty()) return std::nullopt;
  const std::vector<ParameterSpread>& spreads = s.uncertainty->plant;
  const Theta nominal = nominal_theta(s);
  ThetaBox box{nominal, nominal};
  // Every corner of the parameter box (at most 2^9 of them).
  const std::size_t corners = std::size_t{1} << spreads.size();
  for (std::size_t c = 0; c < corners; ++c) {
    PlantParameters p = s.true_parameters;
    for (std::size_t i = 0; i < spreads.size(); ++i) {
      const ParameterSpread& sp = spreads[i];
      const double e = ((c >> i) & 1U) != 0U ? sp.high : sp.low;
      double PlantParameters::*member = plant_parameter(sp.key);
      p.*member = sp.relative ? s.true_parameters.*member * e : e;
    }
    box.include(theta_from(p));
  }
  return box;
}

}  // namespace hyservo

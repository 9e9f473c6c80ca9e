// Scenario files: TOML documents that say everything a run needs (plant, nominal model,
// trajectory, disturbance, simulation settings, controllers and their gains). The format is
// documented in docs/scenarios.md; the shipped ones are in scenarios/.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/parameters.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/model/actuation.hpp"
#include "hyservo/model/plant.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {

/// A scenario that cannot be used. what() reads "FILE:LINE:COLUMN: KEY = VALUE: problem,
/// expected ...".
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Consistent reading of the valve gain (docs/consistent-benchmark.md): the plant's k_g is replaced
/// by the one that makes (13) hold with equality for a reference trajectory, u_sat and γ1.
struct FlowGainSizing {
  double table_flow_gain_m3_per_s_V = 0.0;  ///< k_g as written in [plant]
  double sized_flow_gain_m3_per_s_V = 0.0;  ///< k_g the plant runs with
  double u_sat_V = 0.0;
  double gamma1_V = 0.0;
  double horizon_s = 0.0;
  double sample_period_s = 0.0;
  Trajectory trajectory;
};

/// One uncertain plant parameter: its true value is drawn uniformly from [low, high], as a
/// factor of the scenario's value (relative) or as the value itself (absolute).
struct ParameterSpread {
  std::string key;  ///< a [plant] key, e.g. "mass_kg"
  double low = 1.0;
  double high = 1.0;
  bool relative = true;
  bool operator==(const ParameterSpread&) const = default;
};

/// A uniform interval [low, high]; low == high is a fixed value.
struct Interval {
  double low = 0.0;
  double high = 0.0;
  bool operator==(const Interval&) const = default;
};

/// A family of disturbances around the scenario's: every component's amplitude (or value) is
/// scaled, every window sine's frequency scaled with its window shortened or lengthened to keep
/// the same number of periods, and every start time shifted; one draw per sample, applied to all
/// components alike.
struct DisturbanceFamily {
  std::optional<Interval> amplitude_scale;
  std::optional<Interval> frequency_scale;
  std::optional<Interval> start_shift_s;
  bool empty() const noexcept { return !amplitude_scale && !frequency_scale && !start_shift_s; }
  bool operator==(const DisturbanceFamily&) const = default;
};

/// Ω_θ of Assumption 2, as a box of physical parameters ([uncertainty] in a scenario file), and
/// the disturbance family. The nominal model the controllers use is the scenario's [nominal]
/// (or [plant]) and does not change; only the true plant does.
struct UncertaintySet {
  std::vector<ParameterSpread> plant;  ///< in the order of the [plant] keys
  DisturbanceFamily disturbance;
  // Named, for kUncertaintyFields: the struct holds vectors, so S{} is not a constant
  // expression under every standard library (libc++ 14) and kStructDefault cannot read it.
  static constexpr std::uint64_t kDefaultSeed = 1;
  static constexpr long kDefaultSamples = 100;
  std::uint64_t seed = kDefaultSeed;  ///< default seed of `hyservo montecarlo` and `run --sample`
  long samples = kDefaultSamples;     ///< default sample count
  bool operator==(const UncertaintySet&) const = default;
};

/// A controller the scenario defines: its registered name and its gains as run (in the order of
/// its spec's field table; volt gains multiplied by the volt-gain factor).
struct ControllerSetup {
  std::string name;
  std::vector<double> gains;
};

/// The [controllers] table's own keys, beside its one table per controller.
struct ControllerOptions {
  bool volt_gains_follow_flow_gain = false;
};
inline constexpr Field<ControllerOptions> kControllerOptionFields[] = {
    {{"volt_gains_follow_flow_gain", "", Range::closed(0.0, 1.0), kStructDefault,
      "multiply the volt gains (kr1 and beta of SRISE, RISE, RISE-AW) by k_g,table / k_g,sized; "
      "needs [plant.size_flow_gain]",
      TuneScale::none, false, FieldKind::boolean},
     &ControllerOptions::volt_gains_follow_flow_gain}};

/// [uncertainty]'s own keys (its [uncertainty.plant] keys are the [plant] keys, its
/// [uncertainty.disturbance] keys intervals; docs/scenarios.md).
inline constexpr Field<UncertaintySet> kUncertaintyFields[] = {
    {{"seed", "", Range::closed(0.0, 9.2233720368547758e18),
      static_cast<double>(UncertaintySet::kDefaultSeed),
      "default seed of `hyservo montecarlo` and `run --sample` (--seed overrides)", TuneScale::none,
      false, FieldKind::integer},
     &UncertaintySet::seed},
    {{"samples", "", Range::closed(1.0, 1e8), static_cast<double>(UncertaintySet::kDefaultSamples),
      "default sample count (--samples overrides)", TuneScale::none, false, FieldKind::integer},
     &UncertaintySet::samples}};

/// One changed value: a dotted key of the scenario file ("plant.mass_kg",
/// "controllers.srise.kr1") and a TOML value as text ("36.0", "\"orifice\"", "true").
struct ScenarioOverride {
  std::string key;
  std::string value;
};

struct Scenario {
  std::string name;
  std::string description;
  /// Whether the scenario reproduces the paper (its Case 1 or Case 2, as printed or in the
  /// consistent reading): only then are the paper's claims judged on its run (claims.hpp).
  bool reproduces_paper = false;
  /// `judged_claims`: the claims judged on its run ("1" … "5b"); empty: all of them when
  /// reproduces_paper, none otherwise. Set, it judges those claims on any scenario (the
  /// saturation scenarios judge claims 1 and 2).
  std::vector<std::string> judged_claims;
  std::string source;  ///< file the scenario came from (or "<built-in>")
  std::string plant_model = "linear";
  PlantParameters true_parameters;
  PlantParameters nominal_parameters;
  std::optional<FlowGainSizing> flow_gain_sizing;
  /// Factor applied to the gains that turn errors into volts (kr1, β of SRISE and RISE); 1 unless
  /// [controllers] volt_gains_follow_flow_gain = true, where it is k_g,table / k_g,sized.
  double volt_gain_scale = 1.0;
  SimulationConfig simulation;
  Trajectory trajectory;
  Disturbance disturbance;
  /// The values of the plant model's own fields (PlantSpec::fields), in table order.
  std::vector<double> plant_fields;
  /// [plant.spool], [plant.friction], [plant.end_stops]: what the true plant has beyond the
  /// design model (actuation.hpp); none by default.
  ActuatorOptions actuator;
  /// The controllers the scenario defines, in the registry's listing order.
  std::vector<ControllerSetup> controller_setups;
  /// Their names, in the same order.
  std::vector<std::string> controllers;
  const ControllerSetup* find_controller(std::string_view name) const noexcept;
  ControllerSetup* find_controller(std::string_view name) noexcept;
  std::optional<UncertaintySet> uncertainty;
  /// FNV-1a hash of the scenario text and overrides: tells partial results of different
  /// scenarios apart.
  std::uint64_t digest = 0;
  /// The overrides applied to the file's text (`run --set`, a batch grid point), in order.
  std::vector<ScenarioOverride> overrides;
};

/// Parses a scenario from TOML text; `source_name` is used in error messages.
Scenario parse_scenario(std::string_view toml_text, const std::string& source_name);

/// The same, with values changed before validation: an overridden value is checked exactly as
/// one written in the file (a key that does not exist there is added, and rejected if unknown).
Scenario parse_scenario(std::string_view toml_text, const std::string& source_name,
                        const std::vector<ScenarioOverride>& overrides);
/// The largest scenario file read (a larger one, or an endless one such as /dev/zero, is
/// refused with a message).
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{16} << 20;
/// Reads the whole file at `path` into `text`, in chunks of at most `limit` bytes in all; false,
/// with the reason in `why` ("cannot open scenario file", "is a folder, not a scenario file",
/// "larger than 16 MiB; ..."; `noun` names the kind of file), when it cannot be read or is
/// larger (an endless file such as /dev/zero is refused, not read to its end).
bool read_input_file(const std::filesystem::path& path, std::string& text, std::string& why,
                     std::size_t limit = kMaxScenarioBytes,
                     const std::string& noun = "scenario file");
/// Reads and parses a scenario file. Throws ScenarioError (including for an unreadable file).
Scenario load_scenario(const std::filesystem::path& path);
/// The same with overrides applied before validation (as parse_scenario above).
Scenario load_scenario(const std::filesystem::path& path,
                       const std::vector<ScenarioOverride>& overrides);
/// A number as the VALUE of an override: integral values as TOML integers (accepted for real
/// fields too), others in shortest round-trip form, and nan, inf, -inf by name.
std::string toml_number(double v);
/// Parses "KEY=VALUE" (a dotted key, a TOML value as text: 0.005, "orifice", true). Throws
/// ScenarioError naming the text when there is no '=' or either side is empty.
ScenarioOverride parse_override(const std::string& text);
/// The built-in default: scenarios/consistent-case1.toml, compiled in.
Scenario default_scenario();
std::string_view default_scenario_text() noexcept;

/// The true plant of the scenario, built by its registered plant model.
PlantModel make_plant(const Scenario& s);
/// The RK4 substeps a run of the scenario uses (its plant model's rule: simulation.substeps, or
/// from the model's fastest mode), for the true plant `truth` (default: the scenario's own).
int run_substeps(const Scenario& s);
int run_substeps(const Scenario& s, const PlantParameters& truth);
/// Theta of the nominal parameters.
Theta nominal_theta(const Scenario& s) noexcept;
/// Ω_θ of Assumption 2 from [uncertainty.plant]: the box of θ over every corner of the
/// parameter box (each θi is monotone in each parameter over its physical range), widened to
/// hold θn; nullopt without [uncertainty.plant].
std::optional<ThetaBox> uncertainty_theta_box(const Scenario& s);
/// What the scenario's controllers are designed from (its trajectory is referenced, not copied).
ControllerContext controller_context(const Scenario& s);
/// Throws ScenarioError if the scenario does not define `name`.
std::unique_ptr<Controller> make_controller(const Scenario& s, std::string_view name);

/// The gains of controller `name` as a typed struct through its field table (as run), if the
/// scenario defines it: gains_of<RiseGains>(s, "rise", kRiseGainFields).
template <class G, std::size_t N>
std::optional<G> gains_of(const Scenario& s, std::string_view name, const Field<G> (&table)[N]) {
  const ControllerSetup* c = s.find_controller(name);
  if (!c) return std::nullopt;
  return from_field_values<G>(c->gains, table);
}

/// Names of the controllers registered (built in, in the program, or from plugins).
std::vector<std::string> known_controllers();

/// A gain of a controller the scenario defines, as written in the file (volt gains divided by
/// the volt-gain factor again); throws std::invalid_argument naming what does not exist.
double gain_as_written(const Scenario& s, std::string_view controller, std::string_view gain);
/// Sets it (the value as written; the scaling is applied as the parser would).
void set_gain_as_written(Scenario& s, std::string_view controller, std::string_view gain,
                         double value);

}  // namespace hyservo

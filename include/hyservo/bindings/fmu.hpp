// FMI 2.0 co-simulation FMUs of a controller or of the plant (docs/fmu.md): the variables, the
// modelDescription.xml and the .fmu archive. The FMU's binary (src/bindings/fmu/) is the library
// behind the FMI functions; it reads the scenario and these options from its resources and rebuilds
// the same variable list, so the value references agree by construction.
//
// Sampling (as a Simulink discrete block): the communication step is the controller period T_s.
// Controller FMU: doStep(t_k, T_s) reads the inputs set for t_k, computes u_cmd(t_k) and holds it;
// read after the step, the output is the command for [t_k, t_{k+1}) (a master that steps the
// controller before the plant, Gauss-Seidel, gets hyservo's loop exactly). Plant FMU: its outputs
// are the state at the current communication point; doStep(t_k, T_s) integrates [t_k, t_{k+1})
// with the inputs held.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hyservo {

struct Scenario;

enum class FmuKind { controller, plant };

struct FmuOptions {
  FmuKind kind = FmuKind::controller;
  std::string controller;         ///< registered name (kind = controller)
  bool reference_inputs = false;  ///< controller: take x1d and its derivatives as inputs
};

enum class FmuCausality { parameter, input, output };
enum class FmuRole {
  gain,              ///< controller gain: [controllers.<c>] <name>
  plant_parameter,   ///< [plant] <name>
  scenario_force,    ///< plant: apply the scenario's disturbance inside (Boolean)
  measurement,       ///< controller input: Measurement field
  reference,         ///< controller input: reference (reference_inputs)
  plant_input,       ///< plant input: u_V or f_N
  command,           ///< controller output: u_cmd_V
  internal,          ///< controller output: an internal signal
  reference_output,  ///< controller output: the reference it used (x1d_m)
  state_output       ///< plant output: Measurement field
};

struct FmuVariable {
  std::string name;
  unsigned value_reference = 0;
  FmuCausality causality = FmuCausality::input;
  FmuRole role = FmuRole::measurement;
  bool boolean = false;         ///< fmi2Boolean instead of fmi2Real
  std::optional<double> start;  ///< parameters and inputs
  std::string unit;             ///< SI, as in the field tables ("" dimensionless)
  std::string description;
};

/// The FMU's variables for the scenario text (parameter starts as written in it, else their
/// declared defaults). Throws ScenarioError / std::invalid_argument for a bad scenario or a
/// controller the scenario does not define.
std::vector<FmuVariable> fmu_variables(const std::string& text, const std::string& source,
                                       const FmuOptions& options);
/// The same from the scenario parse_scenario(text, source) gave (the parse is what costs: a
/// flow gain sized by (13) scans the reference over its horizon).
std::vector<FmuVariable> fmu_variables(const Scenario& scenario, const std::string& text,
                                       const std::string& source, const FmuOptions& options);
/// "hyservo_<controller>" or "hyservo_plant".
std::string fmu_model_identifier(const FmuOptions& options);
/// A GUID from the scenario text, the options and the library version.
std::string fmu_guid(const std::string& text, const FmuOptions& options);
/// A unit as FMI 2.0's <BaseUnit .../>: its exponents of kg, m, s, A, K, mol, cd and rad, from
/// products and one quotient of the symbols hyservo's fields use ("m^3/(s*V)": kg="-1" m="1"
/// s="2" A="1"); "" for a unit it does not know ("-", "(factor)").
std::string fmu_base_unit(const std::string& unit);
/// modelDescription.xml (FMI 2.0, co-simulation, fixed step T_s); each Unit with its BaseUnit.
std::string fmu_model_description(const std::string& text, const std::string& source,
                                  const FmuOptions& options);
/// The options as the FMU's resources/hyservo_fmu.txt holds them, and back.
std::string fmu_options_text(const FmuOptions& options);
FmuOptions fmu_options_from_text(const std::string& text);

/// Writes DIR/<modelIdentifier>.fmu (written beside, then renamed): modelDescription.xml,
/// binaries/linux64/<modelIdentifier>.so (the FMU binary with the hyservo library beside it),
/// resources/ (the scenario and the options), documentation/index.html. Returns its path.
/// Throws std::runtime_error when the FMU binary cannot be found or the archive not written.
std::filesystem::path export_fmu(const std::string& text, const std::string& source,
                                 const FmuOptions& options, const std::filesystem::path& dir);

}  // namespace hyservo

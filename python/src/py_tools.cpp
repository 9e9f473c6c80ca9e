#include "py_tools.hpp"

#include <pybind11/stl.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/bindings/fmu.hpp"
#include "hyservo/hyservo.hpp"
#include "py_interrupt.hpp"

namespace py = pybind11;

namespace hyservo::python {
namespace {

// The tuning's options as `hyservo tune` takes them (TuneSettings' defaults where not given).
struct TuneArgs {
  std::string controller, objective = "max";
  long samples = 0;
  std::optional<std::uint64_t> seed;
  std::optional<int> max_evaluations;
  double max_variation_per_u_sat = 20.0;  ///< as `--max-variation`: V_max = this x u_sat
  std::optional<double> min_phase_margin_deg, min_gain_margin_dB, max_peak_sensitivity;
  bool require_lambda_pd = true;
  bool allow_saturation = false;
  int threads = 0;
};

TuneSettings settings_of(const TuneArgs& a, const Scenario& s) {
  if (a.objective != "max" && a.objective != "rms") {
    throw std::invalid_argument("tune: objective '" + a.objective + "': expected 'max' or 'rms'");
  }
  if (a.samples < 0 || a.samples > 100000) {
    throw std::invalid_argument("tune: samples = " + std::to_string(a.samples) +
                                ": expected 0 ... 100000");
  }
  if (a.max_evaluations && (*a.max_evaluations < 1 || *a.max_evaluations > 100000)) {
    throw std::invalid_argument("tune: max_evaluations = " + std::to_string(*a.max_evaluations) +
                                ": expected 1 ... 100000");
  }
  if (!(a.max_variation_per_u_sat > 0.0)) {
    throw std::invalid_argument("tune: max_variation_per_u_sat must be > 0");
  }
  if (a.max_peak_sensitivity && !(*a.max_peak_sensitivity > 0.0)) {
    throw std::invalid_argument("tune: max_peak_sensitivity must be > 0");
  }
  if (a.samples > 0 && !s.uncertainty) {
    throw std::invalid_argument("tune: samples = " + std::to_string(a.samples) + ": " + s.source +
                                " has no [uncertainty] table to draw them from");
  }
  TuneSettings t;
  t.controller = a.controller;
  t.objective = a.objective == "rms" ? TuneObjective::rms_error : TuneObjective::max_error;
  t.samples = a.samples;
  t.seed = a.seed.value_or(t.seed);
  t.max_evaluations = a.max_evaluations.value_or(t.max_evaluations);
  t.max_variation_V_per_s = a.max_variation_per_u_sat * s.simulation.u_sat_V;
  t.require_lambda_pd = a.require_lambda_pd;
  t.allow_saturation = a.allow_saturation;
  t.min_phase_margin_deg = a.min_phase_margin_deg;
  t.min_gain_margin_dB = a.min_gain_margin_dB;
  t.max_peak_sensitivity = a.max_peak_sensitivity;
  t.threads = a.threads;
  return t;
}

// (tune.json's text, the tuned scenario's text or "" when no gains met every constraint) for the
// scenario `s` that the file's `text` (from `source`) parsed to with the Python overrides.
std::pair<std::string, std::string> tune_py(const Scenario& s, const std::string& text,
                                            const std::string& source, const TuneArgs& args,
                                            const std::string& how) {
  (void)make_controller(s, args.controller);  // an unknown one refused with "did you mean"
  const TuneSettings settings = settings_of(args, s);
  InterruptScope interrupt;
  TuneResult r;
  const auto start = std::chrono::steady_clock::now();
  {
    const py::gil_scoped_release release;
    r = tune(s, settings);
  }
  interrupt.raise_if_interrupted();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string tuned;
  if (r.found_feasible) {
    tuned = tuned_scenario_text(text, source, s, args.controller, r.after,
                                tuned_comment(how, settings, r));
  }
  return {tune_json(s, settings, r, wall).dump(2) + "\n", tuned};
}

std::string export_fmu_py(const std::string& text, const std::string& source,
                          const std::string& controller, bool plant, bool reference_inputs,
                          const std::string& dir) {
  if (plant == !controller.empty()) {
    throw std::invalid_argument("export_fmu: give exactly one of controller=NAME and plant=True");
  }
  if (plant && reference_inputs) {
    throw std::invalid_argument("export_fmu: reference_inputs is for a controller FMU");
  }
  FmuOptions options;
  options.kind = plant ? FmuKind::plant : FmuKind::controller;
  options.controller = controller;
  options.reference_inputs = reference_inputs;
  (void)fmu_variables(text, source, options);  // every input problem, before anything is made
  std::filesystem::create_directories(dir);
  return export_fmu(text, source, options, dir).string();
}

// `hyservo benchmark` on a suite file: (scorecard.json's text, the steps run, the steps kept).
std::tuple<std::string, std::vector<std::string>, std::vector<std::string>> benchmark_py(
    const std::string& suite_path, const std::vector<std::string>& extra, const std::string& out,
    int threads, bool force) {
  const BenchmarkSuite suite = load_benchmark_suite(suite_path);
  BenchmarkSettings settings;
  settings.extra_controllers = extra;
  for (const std::string& c : benchmark_controllers(suite, settings)) (void)controller_spec(c);
  settings.threads = threads;
  settings.redo_changed = force;
  InterruptScope interrupt;
  BenchmarkOutcome o;
  {
    py::gil_scoped_release release;
    o = run_benchmark(suite, settings, out);
  }
  interrupt.raise_if_interrupted();
  return {o.scorecard.dump(2) + "\n", o.ran, o.kept};
}

}  // namespace

void bind_tools(py::module_& m) {
  py::class_<TuneArgs>(m, "TuneArgs")
      .def(py::init<>())
      .def_readwrite("controller", &TuneArgs::controller)
      .def_readwrite("objective", &TuneArgs::objective)
      .def_readwrite("samples", &TuneArgs::samples)
      .def_readwrite("seed", &TuneArgs::seed)
      .def_readwrite("max_evaluations", &TuneArgs::max_evaluations)
      .def_readwrite("max_variation_per_u_sat", &TuneArgs::max_variation_per_u_sat)
      .def_readwrite("require_lambda_pd", &TuneArgs::require_lambda_pd)
      .def_readwrite("allow_saturation", &TuneArgs::allow_saturation)
      .def_readwrite("min_phase_margin_deg", &TuneArgs::min_phase_margin_deg)
      .def_readwrite("min_gain_margin_dB", &TuneArgs::min_gain_margin_dB)
      .def_readwrite("max_peak_sensitivity", &TuneArgs::max_peak_sensitivity)
      .def_readwrite("threads", &TuneArgs::threads);
  m.def("tune", &tune_py);
  m.def("export_fmu", &export_fmu_py);
  m.def("benchmark", &benchmark_py);
}

}  // namespace hyservo::python

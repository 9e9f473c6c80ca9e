// hyservo's Python module, the C++ half (`hyservo._hyservo`): the library's calls on parsed
// scenarios, with the GIL released while C++ runs and Ctrl-C turned into a stop request
// (interrupt.hpp). The Python half (hyservo/__init__.py) gives them their objects: Scenario,
// Result, Table, Controller. Everything that crosses as JSON or CSV text is what the CLI writes,
// produced by the same library functions.
#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <atomic>
#include <csignal>
#include <sstream>
#include <utility>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/document.hpp"
#include "hyservo/theory/theory.hpp"
#include "py_controller.hpp"
#include "py_identify.hpp"
#include "py_interrupt.hpp"
#include "py_tools.hpp"

namespace py = pybind11;
using namespace hyservo;
using python::InterruptScope;

namespace {

using Overrides = std::vector<std::pair<std::string, std::string>>;

std::vector<ScenarioOverride> to_overrides(const Overrides& o) {
  std::vector<ScenarioOverride> out;
  for (const auto& [k, v] : o) out.push_back({k, v});
  return out;
}

std::string json_text(const nlohmann::json& j) {
  return j.dump();
}

// A run's series as a (rows, columns) float64 array, its column names, and the rest as JSON.
py::dict result_dict(const SimulationResult& r, const std::string& summary) {
  const TimeSeries& ts = r.series;
  py::array_t<double> data(
      {static_cast<py::ssize_t>(ts.rows()), static_cast<py::ssize_t>(ts.names.size())});
  auto view = data.mutable_unchecked<2>();
  for (std::size_t c = 0; c < ts.columns.size(); ++c) {
    for (std::size_t i = 0; i < ts.rows(); ++i) {
      view(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(c)) = ts.columns[c][i];
    }
  }
  py::dict d;
  d["controller"] = r.controller;
  d["plant_model"] = r.plant_model;
  d["names"] = ts.names;
  d["data"] = data;
  d["summary"] = summary;
  d["completed"] = r.completed;
  d["failure"] = r.failure;
  return d;
}

// A run of `controller` on the scenario, or on its Monte Carlo sample `sample` of `seed`
// (default: its [uncertainty] seed), as `hyservo run --sample K --seed S` runs it.
py::dict simulate_py(const Scenario& base, const py::object& controller, int record_every,
                     std::optional<std::uint64_t> sample, std::optional<std::uint64_t> seed) {
  if (seed && !sample) {
    throw std::invalid_argument(
        "simulate: seed needs sample (it is the Monte Carlo sample's seed)");
  }
  std::optional<Scenario> drawn;
  if (sample) {
    const std::uint64_t k = seed.value_or(base.uncertainty ? base.uncertainty->seed : 1);
    drawn = apply_draw(base, draw_sample(base, k, *sample));
  }
  const Scenario& s = drawn ? *drawn : base;
  SimulationConfig cfg = s.simulation;
  cfg.record = true;
  cfg.record_every = record_every;
  cfg.validate();
  const PlantModel plant = make_plant(s);
  InterruptScope interrupt;
  SimulationResult r;
  if (py::isinstance<py::str>(controller)) {
    const std::unique_ptr<Controller> c = make_controller(s, controller.cast<std::string>());
    py::gil_scoped_release release;
    r = simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  } else {
    python::PythonController c(controller);  // the GIL stays held: step calls Python
    r = simulate(plant, s.nominal_parameters, c, s.trajectory, s.disturbance, cfg);
    interrupt.raise_if_interrupted();
    c.rethrow_if_failed();
  }
  interrupt.raise_if_interrupted();
  // The summary (its bound (13) scans the whole reference) without the GIL: other Python threads
  // go on meanwhile.
  std::string summary;
  {
    py::gil_scoped_release release;
    summary = json_text(controller_summary_json(s, r));
  }
  return result_dict(r, summary);
}

// A table's columns as Python takes them: [(name, float64 array or list of str)].
py::list columns_py(TableColumns& table) {
  py::list out;
  for (TableColumns::Column& c : table.take()) {
    if (c.is_text) {
      out.append(py::make_tuple(c.name, py::cast(c.texts)));
      continue;
    }
    py::array_t<double> a(static_cast<py::ssize_t>(c.numbers.size()));
    std::copy(c.numbers.begin(), c.numbers.end(), a.mutable_data());
    out.append(py::make_tuple(c.name, a));
  }
  return out;
}

py::list batch_py(const std::string& text, const std::string& source, const Overrides& base,
                  const std::vector<std::pair<std::string, std::vector<std::string>>>& grid,
                  std::vector<std::string> controllers, int threads) {
  std::vector<GridAxis> axes;
  axes.reserve(grid.size());
  for (const auto& [k, v] : grid) axes.push_back({k, v});
  check_grid(axes);  // the CLI's limits: at most kMaxGridVariants combinations
  const auto variants = grid_variants(axes);
  std::vector<Scenario> scenarios;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    std::vector<ScenarioOverride> o = to_overrides(base);
    o.insert(o.end(), variants[v].begin(), variants[v].end());
    try {
      scenarios.push_back(parse_scenario(text, source, o));
    } catch (const ScenarioError& e) {
      throw ScenarioError("variant " + std::to_string(v) + ": " + e.what());
    }
  }
  if (controllers.empty()) controllers = scenarios.front().controllers;
  InterruptScope interrupt;
  std::vector<BatchRun> runs;
  {
    py::gil_scoped_release release;
    runs = run_batch(scenarios, controllers, threads);
  }
  interrupt.raise_if_interrupted();
  TableColumns table;
  batch_rows(axes, variants, runs, table);
  return columns_py(table);
}

// (montecarlo.json's bytes as the CLI writes them, or "" for a shard; samples.csv's columns; the
// partial result for `merge`, from which samples_csv_of() writes samples.csv).
std::tuple<std::string, py::list, std::string> study_texts(const MonteCarloRows& rows) {
  const bool whole = rows.shard.count == 1;
  std::ostringstream partial;  // written piece by piece, as the CLI writes a shard's file
  write_partial_json(partial, rows);
  TableColumns samples;
  sample_rows(rows, samples);
  return {whole ? montecarlo_json(rows, summarize(rows)).dump(2) + "\n" : std::string(),
          columns_py(samples), std::move(partial).str()};
}

std::tuple<std::string, py::list, std::string> montecarlo_py(const Scenario& s,
                                                             const MonteCarloSettings& settings) {
  InterruptScope interrupt;
  MonteCarloRows rows;
  {
    py::gil_scoped_release release;
    rows = run_montecarlo(s, settings);
  }
  interrupt.raise_if_interrupted();
  return study_texts(rows);
}

// `hyservo merge` on (is a path, the text or the path, its name in messages) triples: read (a path
// streamed, as the CLI does), merged, every draw re-derived from the scenario (given, or the path
// the shards ran); the study's texts as montecarlo_py's.
std::tuple<std::string, py::list, std::string> merge_py(
    const std::vector<std::tuple<bool, std::string, std::string>>& partials,
    const Scenario* scenario) {
  MonteCarloRows rows;
  InterruptScope interrupt;  // Ctrl-C ends the wait on a FIFO partial: KeyboardInterrupt
  try {
    py::gil_scoped_release release;
    std::vector<MonteCarloRows> parts;
    std::vector<std::string> sources;
    for (const auto& [is_path, value, source] : partials) {
      try {
        parts.push_back(is_path ? read_partial_file(value) : read_partial(value, source));
        if (parts.size() == 1) check_merge_fits(parts.front());
      } catch (const nlohmann::json::parse_error& e) {
        throw std::invalid_argument(source + ": not JSON: " + e.what());
      }
      sources.push_back(source);
    }
    rows = merge_partials(std::move(parts), sources);
    if (scenario) {
      verify_draws(rows, *scenario, scenario->source);
    } else {
      const std::string path = rows.header.at("source").get<std::string>();
      verify_draws(rows, load_scenario(path), path);
    }
  } catch (const std::invalid_argument&) {
    interrupt.raise_if_interrupted();
    throw;
  }
  return study_texts(rows);
}

void bind_signals(py::module_& m) {
  py::class_<Measurement>(m, "Measurement", "What the controller measures (SI units)")
      .def_readonly("x1_m", &Measurement::x1_m, "x1 = y, position [m]")
      .def_readonly("x2_m_per_s", &Measurement::x2_m_per_s, "x2 = y', velocity [m/s]")
      .def_readonly("x3_m_per_s2", &Measurement::x3_m_per_s2, "x3 = y'', acceleration [m/s^2]")
      .def_readonly("pL_Pa", &Measurement::pL_Pa, "load pressure P_L = P_1 - P_2 [Pa]")
      .def_readonly("p1_Pa", &Measurement::p1_Pa, "P_1 [Pa] (NaN where not modelled)")
      .def_readonly("p2_Pa", &Measurement::p2_Pa, "P_2 [Pa] (NaN where not modelled)")
      .def_readonly("u_applied_V", &Measurement::u_applied_V,
                    "the previous period's input after the limit [V]");
  py::class_<ReferenceSample>(m, "Reference", "The desired trajectory at this sample")
      .def_readonly("x_m", &ReferenceSample::x_m, "x1d [m]")
      .def_readonly("v_m_per_s", &ReferenceSample::v_m_per_s, "x1d' [m/s]")
      .def_readonly("a_m_per_s2", &ReferenceSample::a_m_per_s2, "x1d'' [m/s^2]")
      .def_readonly("j_m_per_s3", &ReferenceSample::j_m_per_s3, "x1d''' [m/s^3]");
}

void bind_scenario(py::module_& m) {
  py::class_<Scenario, std::shared_ptr<Scenario>>(m, "ParsedScenario")
      .def_readonly("name", &Scenario::name)
      .def_readonly("description", &Scenario::description)
      .def_readonly("source", &Scenario::source)
      .def_readonly("plant_model", &Scenario::plant_model)
      .def_readonly("controllers", &Scenario::controllers)
      .def_readonly("digest", &Scenario::digest)
      .def_property_readonly("warnings",
                             [](const Scenario& s) {
                               std::vector<std::string> out;
                               for (const PlausibilityWarning& w : plausibility_warnings(s)) {
                                 out.push_back(w.text());
                               }
                               return out;
                             })
      .def_property_readonly("theta_nominal", [](const Scenario& s) {
        const Theta t = nominal_theta(s);
        return std::make_tuple(t.theta1, t.theta2, t.theta3);
      });
  m.def(
      "parse",
      [](const std::string& text, const std::string& source, const Overrides& o) {
        return std::make_shared<Scenario>(parse_scenario(text, source, to_overrides(o)));
      },
      py::arg("text"), py::arg("source"), py::arg("overrides"));
  m.def("document", [](const std::string& text, const std::string& source, const Overrides& o) {
    return json_text(scenario_document(text, source, to_overrides(o)));
  });
  m.def("key_field", [](const std::string& key) -> std::optional<std::string> {
    const std::optional<FieldInfo> f = scenario_key_field(key);
    if (!f) return std::nullopt;
    return json_text(field_json(*f));
  });
  m.def("default_scenario_text", [] { return std::string(default_scenario_text()); });
}

// The loop's frequency response (studies/frequency_response.hpp): for a registered controller
// with its closed form, for a Python one measured only. Complex arrays of P, L, S, T (and the
// closed form's L where there is one), the per-frequency checks, and freqresp.json's text.
py::dict freqresp_py(const Scenario& s, const py::object& controller,
                     const FrequencyResponseOptions& o) {
  o.validate(s.simulation.period_s, s.simulation.u_sat_V);
  InterruptScope interrupt;
  LoopAnalysis a;
  if (py::isinstance<py::str>(controller)) {
    const std::string name = controller.cast<std::string>();
    (void)make_controller(s, name);  // an unknown name: ScenarioError before anything runs
    py::gil_scoped_release release;
    a = analyse_loop(s, name, o);
  } else {
    python::PythonController c(controller);  // the GIL stays held: step calls Python
    a.measured = estimate_frequency_response(s, c, o);
    a.model_missing = "a Python controller offers no linearisation";
    interrupt.raise_if_interrupted();
    c.rethrow_if_failed();
  }
  interrupt.raise_if_interrupted();
  const auto n = static_cast<py::ssize_t>(a.measured.points.size());
  py::array_t<double> f(n), distortion(n), transient(n), peak_u(n);
  py::array_t<std::complex<double>> plant(n), loop(n), sens(n), comp(n), model(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const MeasuredResponse& p = a.measured.points[static_cast<std::size_t>(i)];
    f.mutable_at(i) = p.response.f_Hz;
    plant.mutable_at(i) = p.response.plant;
    loop.mutable_at(i) = p.response.loop;
    sens.mutable_at(i) = p.response.sensitivity;
    comp.mutable_at(i) = p.response.complementary;
    distortion.mutable_at(i) = p.distortion;
    transient.mutable_at(i) = p.transient;
    peak_u.mutable_at(i) = p.peak_u_V;
    model.mutable_at(i) = a.model_points.empty() ? std::complex<double>(std::nan(""), std::nan(""))
                                                 : a.model_points[static_cast<std::size_t>(i)].loop;
  }
  py::dict d;
  d["f_Hz"] = f;
  d["P"] = plant;
  d["L"] = loop;
  d["S"] = sens;
  d["T"] = comp;
  d["L_model"] = model;
  d["distortion"] = distortion;
  d["transient"] = transient;
  d["peak_u_V"] = peak_u;
  d["json"] = json_text(frequency_response_json(s, o, {a}));
  return d;
}

}  // namespace

PYBIND11_MODULE(_hyservo, m) {
  m.doc() = "hyservo's C++ half; use the hyservo package";
  m.attr("__version__") = kVersion;
  py::register_exception<ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  bind_signals(m);
  bind_scenario(m);
  m.def("simulate", &simulate_py, py::arg("scenario"), py::arg("controller"),
        py::arg("record_every"), py::arg("sample") = py::none(), py::arg("seed") = py::none());
  python::bind_tools(m);
  m.def("batch", &batch_py);
  m.def("montecarlo", [](const Scenario& s, std::optional<long> samples,
                         std::optional<std::uint64_t> seed, std::vector<std::string> controllers,
                         int threads, const std::string& shard,
                         std::optional<std::size_t> samples_together) {
    if (!s.uncertainty) {
      throw ScenarioError(s.source +
                          ": the scenario has no [uncertainty] table (the set to draw the true "
                          "plant from; docs/robustness.md shows one)");
    }
    MonteCarloSettings settings;
    settings.samples = samples.value_or(s.uncertainty->samples);
    settings.seed = seed.value_or(s.uncertainty->seed);
    settings.controllers = std::move(controllers);
    settings.threads = threads;
    if (!shard.empty()) settings.shard = parse_shard(shard);
    if (samples_together) settings.samples_together = *samples_together;
    return montecarlo_py(s, settings);
  });
  m.def("merge", &merge_py);
  // samples.csv's bytes, as the CLI writes them, from a study's partial result.
  m.def("samples_csv_of", [](const std::string& partial) {
    const MonteCarloRows rows = read_partial(partial, "partial");
    return samples_csv(rows);
  });
  // A scenario file's bytes through the CLI's capped reader: (true, text) or (false, the reason).
  // A FIFO is waited on until it writes (input_file.hpp), without the GIL; Ctrl-C ends the wait.
  m.def("read_scenario_file", [](const std::string& path) {
    std::string text, why;
    InterruptScope interrupt;
    const bool ok = [&] {
      py::gil_scoped_release release;
      return read_input_file(path, text, why);
    }();
    interrupt.raise_if_interrupted();
    return std::pair<bool, py::bytes>(ok, py::bytes(ok ? text : why));
  });

  py::class_<FrequencyResponseOptions>(m, "FrequencyResponseOptions")
      .def(py::init<>())
      .def_readwrite("amplitude_V", &FrequencyResponseOptions::amplitude_V)
      .def_readwrite("from_Hz", &FrequencyResponseOptions::from_Hz)
      .def_readwrite("to_Hz", &FrequencyResponseOptions::to_Hz)
      .def_readwrite("per_decade", &FrequencyResponseOptions::per_decade)
      .def_readwrite("settle_s", &FrequencyResponseOptions::settle_s)
      .def_readwrite("window_s", &FrequencyResponseOptions::window_s)
      .def_readwrite("refine_margins", &FrequencyResponseOptions::refine_margins);
  m.def("freqresp", &freqresp_py);
  python::bind_identification(m);
  py::class_<python::PythonControllerClass>(m, "ControllerClass")
      .def(py::init<py::object, bool>())
      .def_property_readonly("name", &python::PythonControllerClass::name)
      .def("close", &python::PythonControllerClass::close)
      .def("rethrow_if_failed", &python::PythonControllerClass::rethrow_if_failed);
  m.def("parse_grid_axis", [](const std::string& text) { return parse_grid_axis(text).values; });
  m.def("check", [](const Scenario& s, bool with_identity) {
    TheoryReport r;
    {
      py::gil_scoped_release release;
      r = check_theory(s, with_identity);
    }
    return json_text(theory_json(r));
  });
  m.def("controllers", [] { return json_text(controllers_json()); });
  m.def("plants", [] { return json_text(plants_json()); });
  m.def("load_plugin", [](const std::string& path) { Registry::instance().load_plugin(path); });
  m.def("metric_names", [] {
    std::vector<std::string> names;
    for (const MetricInfo& mi : kMetrics) names.emplace_back(mi.name);
    return names;
  });
}

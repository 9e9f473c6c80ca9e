// The module's identification calls (studies/excitation.hpp, identify.hpp): numpy arrays in,
// the estimate and its JSON (what `hyservo identify` writes) out.
#include "py_identify.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"

namespace py = pybind11;

namespace hyservo::python {
namespace {

std::vector<double> to_vector(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& a, const char* name) {
  if (a.ndim() != 1) {
    throw std::invalid_argument(std::string("identify: ") + name + " must be one-dimensional");
  }
  return std::vector<double>(a.data(), a.data() + a.size());
}

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// time, u, x1 as a log: uniform time (as read_log checks it), equal lengths.
MeasuredLog log_of(const py::array_t<double, py::array::c_style | py::array::forcecast>& time,
                   const py::array_t<double, py::array::c_style | py::array::forcecast>& u,
                   const py::array_t<double, py::array::c_style | py::array::forcecast>& x1) {
  MeasuredLog log;
  log.source = "hyservo.identify";
  const std::vector<double> t = to_vector(time, "time");
  log.u_V = to_vector(u, "u");
  log.x1_m = to_vector(x1, "x1");
  if (t.size() != log.u_V.size() || t.size() != log.x1_m.size()) {
    throw std::invalid_argument("identify: time, u and x1 have " + std::to_string(t.size()) + ", " +
                                std::to_string(log.u_V.size()) + " and " +
                                std::to_string(log.x1_m.size()) + " samples; expected one length");
  }
  if (t.size() < 2) throw std::invalid_argument("identify: time has fewer than two samples");
  try {
    log.period_s = uniform_step(t);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("identify: ") + e.what());
  }
  return log;
}

// The options given by name (a dict from Python: numbers, or a choice's text), set through the
// field table; the others keep their declared defaults. An unknown name is a ValueError.
template <class S, std::size_t N>
S options_of(const py::dict& given, const Field<S> (&table)[N], const char* what) {
  S s{};
  for (const auto& [key, value] : given) {
    const std::string name = py::str(key);
    const Field<S>* f = nullptr;
    for (const Field<S>& x : table) f = x.info.name == name ? &x : f;
    if (f == nullptr) {
      throw std::invalid_argument(std::string(what) + ": no option '" + name + "'");
    }
    if (f->info.kind == FieldKind::choice) {
      const std::string text = py::str(value);
      std::size_t k = 0;
      while (k < f->info.choices.size() && f->info.choices[k] != text) ++k;
      if (k == f->info.choices.size()) {
        std::string message(what);
        message += ": ";
        message += name;
        message += " = '";
        message += text;
        message += "': expected ";
        message += describe_range(f->info);
        throw std::invalid_argument(message);
      }
      f->set(s, static_cast<double>(k));
    } else {
      double v = 0.0;
      try {
        v = py::cast<double>(value);
      } catch (const py::cast_error&) {
        throw std::invalid_argument(std::string(what) + ": " + name + " = " +
                                    std::string(py::repr(value)) + ": expected a number");
      }
      f->set(s, v);
    }
  }
  return s;
}

}  // namespace

void bind_identification(py::module_& m) {
  m.def("identify", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& time,
                       const py::array_t<double, py::array::c_style | py::array::forcecast>& u,
                       const py::array_t<double, py::array::c_style | py::array::forcecast>& x1,
                       const Scenario& s, const py::dict& options) {
    const MeasuredLog log = log_of(time, u, x1);
    const IdentifyOptions o = options_of(options, kIdentifyFields, "identify");
    Identification id;
    {
      py::gil_scoped_release release;
      id = identify_design_model(log, o);
    }
    std::optional<std::string> fragment;
    std::optional<std::string> no_fragment;
    try {
      fragment = identified_fragment(id, s.true_parameters, log.source);
    } catch (const std::invalid_argument& e) {
      no_fragment = e.what();
    }
    py::dict out;
    out["json"] = identification_json(id, log).dump();
    out["x1_model"] = to_array(id.simulated_x1_m);
    out["fragment"] = fragment;
    out["no_fragment"] = no_fragment;
    return out;
  });
  m.def("excite", [](const Scenario& s, const py::dict& options, bool respond, bool loaded) {
    const ExcitationOptions o = options_of(options, kExcitationFields, "excite");
    const std::vector<double> u = excitation_signal(o, s.simulation.period_s);
    py::dict out;
    out["time"] = to_array([&] {
      std::vector<double> t(u.size());
      for (std::size_t i = 0; i < t.size(); ++i)
        t[i] = static_cast<double>(i) * s.simulation.period_s;
      return t;
    }());
    out["u"] = to_array(u);
    if (respond) {
      std::string failure;
      MeasuredLog log;
      {
        py::gil_scoped_release release;
        log = excitation_log(s, u, &failure, loaded);
      }
      out["x1"] = to_array(log.x1_m);
      out["pL"] = to_array(log.pL_Pa);
      out["f"] = to_array(log.f_N);
      out["failure"] = failure;
    }
    return out;
  });
}

}  // namespace hyservo::python

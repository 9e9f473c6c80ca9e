// The frequency response as CSV, JSON and a table, and the closed form beside the measurement.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "hyservo/io/output.hpp"
#include "hyservo/studies/frequency_response.hpp"

namespace hyservo {
namespace {

using nlohmann::json;

double degrees(std::complex<double> z) {
  return std::arg(z) * 180.0 / M_PI;
}

std::string cell(double v) {
  if (!std::isfinite(v)) return std::isinf(v) ? "inf" : "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

LoopAnalysis analyse_loop(const Scenario& s, std::string_view controller,
                          const FrequencyResponseOptions& o) {
  LoopAnalysis a;
  a.measured = estimate_frequency_response(s, controller, o);
  try {
    a.model.emplace(s, controller, s.simulation.initial.y_m);
  } catch (const std::invalid_argument& e) {
    a.model_missing = e.what();
    return a;
  }
  for (const MeasuredResponse& p : a.measured.points)
    a.model_points.push_back(a.model->at(p.response.f_Hz));
  const double from =
      a.measured.points.empty() ? o.from_Hz : a.measured.points.front().response.f_Hz;
  a.model_margins = a.model->margins(from, std::max(o.to_Hz, from));
  return a;
}

std::string frequency_response_csv(const std::vector<LoopAnalysis>& analyses) {
  std::ostringstream out;
  out.precision(10);
  out << "controller,f_Hz,P_abs_m_per_V,P_deg,L_abs,L_deg,S_abs,T_abs,T_deg,distortion,transient,"
         "peak_u_V,model_L_abs,model_L_deg\n";
  for (const LoopAnalysis& a : analyses) {
    for (std::size_t i = 0; i < a.measured.points.size(); ++i) {
      const MeasuredResponse& p = a.measured.points[i];
      const LoopResponse& r = p.response;
      out << a.measured.controller << ',' << r.f_Hz << ',' << std::abs(r.plant) << ','
          << degrees(r.plant) << ',' << std::abs(r.loop) << ',' << degrees(r.loop) << ','
          << std::abs(r.sensitivity) << ',' << std::abs(r.complementary) << ','
          << degrees(r.complementary) << ',' << p.distortion << ',' << p.transient << ','
          << p.peak_u_V << ',';
      if (i < a.model_points.size()) {
        out << std::abs(a.model_points[i].loop) << ',' << degrees(a.model_points[i].loop);
      } else {
        out << ',';
      }
      out << '\n';
    }
  }
  return out.str();
}

json frequency_response_json(const Scenario& s, const FrequencyResponseOptions& o,
                             const std::vector<LoopAnalysis>& analyses) {
  json j;
  j["scenario"] = s.name;
  j["source"] = s.source;
  j["plant_model"] = s.plant_model;
  j["period_s"] = s.simulation.period_s;
  j["u_sat_V"] = s.simulation.u_sat_V;
  j["options"] = {
      {"amplitude_V", o.amplitude_V},      {"from_Hz", o.from_Hz},   {"to_Hz", o.to_Hz},
      {"per_decade", o.per_decade},        {"settle_s", o.settle_s}, {"window_s", o.window_s},
      {"refine_margins", o.refine_margins}};
  std::vector<std::string> names;
  for (const LoopAnalysis& a : analyses) {
    const FrequencyResponse& m = a.measured;
    names.push_back(m.controller);
    json c;
    c["completed"] = m.completed;
    if (!m.completed) c["failure"] = m.failure;
    c["position_m"] = m.position_m;
    c["measured"] = margins_json(m.margins);
    double distortion = 0.0, transient = 0.0, peak_u = 0.0;
    for (const MeasuredResponse& p : m.points) {
      distortion = std::max(distortion, p.distortion);
      transient = std::max(transient, p.transient);
      peak_u = std::max(peak_u, p.peak_u_V);
    }
    c["largest_distortion"] = distortion;
    c["largest_transient"] = transient;
    c["peak_u_V"] = peak_u;
    if (a.model_margins) {
      c["model"] = margins_json(*a.model_margins);
      c["model"]["left_out"] = a.model->left_out();
      c["model"]["closed_loop_spectral_radius"] = a.model->closed_loop_spectral_radius();
    } else {
      c["model"] = nullptr;
      c["model_missing"] = a.model_missing;
    }
    j["controllers"][m.controller] = c;
  }
  j["schema"] = {{"controllers", controller_styles(names)}};
  return j;
}

std::string frequency_response_table(const std::vector<LoopAnalysis>& analyses) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %-9s %9s %9s %9s %9s %9s %7s %10s\n", "controller", "",
                "GM [dB]", "at [Hz]", "PM [deg]", "at [Hz]", "BW [Hz]", "Ms", "distortion");
  out << line;
  for (const LoopAnalysis& a : analyses) {
    auto row = [&](const char* what, const LoopMargins& m, const std::string& tail) {
      std::snprintf(line, sizeof line, "%-10s %-9s %9s %9s %9s %9s %9s %7s %10s\n",
                    a.measured.controller.c_str(), what, cell(m.gain_margin_dB).c_str(),
                    cell(m.phase_crossover_Hz).c_str(), cell(m.phase_margin_deg).c_str(),
                    cell(m.gain_crossover_Hz).c_str(), cell(m.bandwidth_Hz).c_str(),
                    cell(m.peak_sensitivity).c_str(), tail.c_str());
      out << line;
    };
    double distortion = 0.0;
    for (const MeasuredResponse& p : a.measured.points)
      distortion = std::max(distortion, p.distortion);
    row("measured", a.measured.margins, cell(distortion));
    if (a.model_margins) row("linear", *a.model_margins, "");
    if (!a.measured.completed)
      out << "  " << a.measured.controller << ": stopped: " << a.measured.failure << "\n";
    if (a.model) {
      const double rho = a.model->closed_loop_spectral_radius();
      out << "  " << a.measured.controller << ": the linear loop is "
          << (rho < 1.0 ? "stable" : "unstable") << " (largest |eigenvalue| " << std::to_string(rho)
          << ")\n";
    }
    if (a.model && !a.model->left_out().empty())
      out << "  " << a.measured.controller << ": the linear loop leaves out " << a.model->left_out()
          << "\n";
  }
  return out.str();
}

}  // namespace hyservo

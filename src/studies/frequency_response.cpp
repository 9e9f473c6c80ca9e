#include "hyservo/studies/frequency_response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include "hyservo/core/fields.hpp"
#include "hyservo/engine/simulator.hpp"
#include "injected.hpp"

namespace hyservo {
namespace {

using Complex = std::complex<double>;

// The recorded columns the estimate needs.
class Columns final : public SeriesSink {
 public:
  std::vector<double> x1, u, u_cmd;
  void begin(const std::vector<std::string>& names) override {
    auto index = [&](const char* n) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
    };
    ix_ = index("x1_m");
    iu_ = index("u_V");
    ic_ = index("u_cmd_V");
  }
  void row(std::span<const double> v) override {
    x1.push_back(v[ix_]);
    u.push_back(v[iu_]);
    u_cmd.push_back(v[ic_]);
  }
  void end(bool) override {}

 private:
  std::size_t ix_ = 0, iu_ = 0, ic_ = 0;
};

// The DFT of x[first … first + n) at `cycles` cycles per window.
Complex dft(const std::vector<double>& x, std::size_t first, std::size_t n, long cycles) {
  Complex sum(0.0, 0.0);
  const double step = -2.0 * M_PI / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = step * static_cast<double>(i * static_cast<std::size_t>(cycles) % n);
    sum += x[first + i] * Complex(std::cos(a), std::sin(a));
  }
  return sum;
}

// The window of a frequency: `cycles` whole cycles in `samples` periods.
struct Window {
  long cycles = 0;
  std::size_t samples = 0;
};

Window window_for(double f_Hz, const FrequencyResponseOptions& o, double period_s) {
  const long cycles = std::max<long>(4, std::lround(std::ceil(f_Hz * o.window_s)));
  const auto samples =
      static_cast<std::size_t>(std::lround(static_cast<double>(cycles) / (f_Hz * period_s)));
  return {cycles, samples};
}

}  // namespace

void FrequencyResponseOptions::validate(double period_s, double u_sat_V) const {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  const double top = highest_analysed_Hz(period_s);
  if (!(std::isfinite(amplitude_V) && amplitude_V > 0.0))
    fail("amplitude_V = " + toml_number(amplitude_V) + ": expected a number > 0");
  if (!(amplitude_V < u_sat_V))
    fail("amplitude_V = " + toml_number(amplitude_V) + ": expected below simulation.u_sat_V = " +
         toml_number(u_sat_V) + " V (a larger sine only holds the valve at its limit)");
  if (!(from_Hz > 0.0 && from_Hz <= to_Hz))
    fail("from_Hz = " + toml_number(from_Hz) + ": expected > 0 and <= to_Hz (" +
         toml_number(to_Hz) + ")");
  if (!(to_Hz <= top))
    fail("to_Hz = " + toml_number(to_Hz) +
         ": expected <= 0.45 / simulation.period_s = " + toml_number(top) + " Hz");
  if (per_decade < 1 || per_decade > 1000)
    fail("per_decade = " + std::to_string(per_decade) + ": expected 1 to 1000");
  if (!(settle_s >= 0.0 && settle_s <= 1e4))
    fail("settle_s = " + toml_number(settle_s) + ": expected 0 to 1e4 s");
  if (!(window_s > 0.0 && window_s <= 1e4))
    fail("window_s = " + toml_number(window_s) + ": expected > 0 and <= 1e4 s");
  // The longest run is at from_Hz: a window of max(4 cycles, window_s rounded up to cycles).
  const double window = std::max(4.0 / from_Hz, window_s + 1.0 / from_Hz);
  const double periods = (settle_s + 2.0 / from_Hz + 2.0 * window) / period_s;
  if (!(periods <= kMaxPeriodsPerFrequency))
    fail("from_Hz = " + toml_number(from_Hz) + " with window_s = " + toml_number(window_s) +
         " s and settle_s = " + toml_number(settle_s) + " s: a frequency's run of " +
         toml_number(periods) + " periods, more than " + toml_number(kMaxPeriodsPerFrequency) +
         "; raise from_Hz or shorten the windows");
}

MeasuredResponse measure_frequency(const Scenario& s, std::string_view controller,
                                   const FrequencyResponseOptions& o, double f_Hz) {
  const std::unique_ptr<Controller> c = make_controller(s, controller);
  return measure_frequency(s, *c, o, f_Hz);
}

MeasuredResponse measure_frequency(const Scenario& s, Controller& controller,
                                   const FrequencyResponseOptions& o, double f_Hz) {
  const double T = s.simulation.period_s;
  const Window w = window_for(f_Hz, o, T);
  const double f = static_cast<double>(w.cycles) / (static_cast<double>(w.samples) * T);
  const auto settle = static_cast<std::size_t>(std::ceil((o.settle_s + 2.0 / f) / T));
  SimulationConfig cfg = s.simulation;
  cfg.record = true;
  cfg.record_every = 1;
  cfg.horizon_s = static_cast<double>(settle + 2 * w.samples) * T;
  const double x0 = s.simulation.initial.y_m;
  const std::size_t periods = settle + 2 * w.samples;
  std::vector<double> sine(periods + 1);
  for (std::size_t k = 0; k < sine.size(); ++k) {
    sine[k] = o.amplitude_V * std::sin(2.0 * M_PI * f * T * static_cast<double>(k));
  }
  detail::Injected injected(controller, sine, s.simulation.u_sat_V);
  Columns c;
  const SimulationResult r = simulate(make_plant(s), s.nominal_parameters, injected,
                                      ConstantTrajectory{x0}, Disturbance{}, cfg, nullptr, &c);
  if (!r.completed) throw std::runtime_error(r.failure);
  const std::size_t rows = c.u.size();
  if (rows < periods || rows > sine.size()) throw std::runtime_error("the run was stopped");
  std::vector<double> own(rows);
  for (std::size_t k = 0; k < rows; ++k) own[k] = c.u_cmd[k] - sine[k];  // the controller's own
  MeasuredResponse m;
  auto loop_at = [&](std::size_t first) {
    const Complex u = dft(c.u, first, w.samples, w.cycles);
    const Complex cc = dft(own, first, w.samples, w.cycles);
    return std::pair{u, cc};
  };
  const std::size_t last = rows - w.samples, before = last - w.samples;
  const auto [u, cc] = loop_at(last);
  const auto [u0, cc0] = loop_at(before);
  const Complex wf = dft(sine, last, w.samples, w.cycles);
  const Complex x1 = dft(c.x1, last, w.samples, w.cycles);
  m.response = LoopResponse{f, x1 / u, -cc / u, u / wf, -cc / wf};
  m.transient = std::abs(-cc / u - (-cc0 / u0)) / std::abs(cc / u);
  double harmonics = 0.0;
  for (long h = 2; h <= 5 && 2 * h * w.cycles < static_cast<long>(w.samples); ++h) {
    harmonics += std::norm(dft(own, last, w.samples, h * w.cycles));
  }
  m.distortion = std::sqrt(harmonics) / std::abs(cc);
  for (std::size_t k = before; k < rows; ++k) m.peak_u_V = std::max(m.peak_u_V, std::fabs(c.u[k]));
  return m;
}

namespace {

// A crossover measured again: the secant in log f on g(L) (log |L|, or the phase's distance from
// −180°), from the grid's two measured points around it (three more runs). Returns the last point
// measured (b when g does not separate them).
template <class G>
MeasuredResponse refine(const Scenario& s, Controller& controller,
                        const FrequencyResponseOptions& o, const MeasuredResponse& a,
                        const MeasuredResponse& b, G g) {
  double la = std::log(a.response.f_Hz), lb = std::log(b.response.f_Hz);
  double ga = g(a.response), gb = g(b.response);
  MeasuredResponse last = b;
  for (int i = 0; i < 3 && ga != gb; ++i) {
    const double lc = lb - gb * (lb - la) / (gb - ga);
    last = measure_frequency(s, controller, o, std::exp(lc));
    la = lb;
    ga = gb;
    lb = std::log(last.response.f_Hz);
    gb = g(last.response);
  }
  return last;
}

double log_gain(const LoopResponse& r) {
  return std::log(std::abs(r.loop));
}
double phase_from_180(const LoopResponse& r) {
  // ∠L + 180° wrapped to (−180°, 180°]: zero at a phase crossover.
  return std::arg(-r.loop);
}

// The peak of |S| between the grid's neighbours of its largest: a golden-section search in
// log f (twelve more runs).
void refine_peak_sensitivity(const Scenario& s, Controller& controller,
                             const FrequencyResponseOptions& o,
                             const std::vector<LoopResponse>& grid, LoopMargins& m) {
  std::size_t i = 0;
  while (i + 1 < grid.size() && grid[i].f_Hz < m.peak_sensitivity_Hz) ++i;
  if (grid.size() < 2) return;
  // Between the neighbours of the largest (its one neighbour at an end of the grid).
  double a = std::log(grid[i == 0 ? 0 : i - 1].f_Hz);
  double b = std::log(grid[std::min(i + 1, grid.size() - 1)].f_Hz);
  auto peak = [&](double lf) {
    const MeasuredResponse r = measure_frequency(s, controller, o, std::exp(lf));
    if (std::abs(r.response.sensitivity) > m.peak_sensitivity) {
      m.peak_sensitivity = std::abs(r.response.sensitivity);
      m.peak_sensitivity_Hz = r.response.f_Hz;
    }
    return std::abs(r.response.sensitivity);
  };
  const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - golden * (b - a), d = a + golden * (b - a);
  double fc = peak(c), fd = peak(d);
  for (int k = 0; k < 10; ++k) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - golden * (b - a);
      fc = peak(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + golden * (b - a);
      fd = peak(d);
    }
  }
}

}  // namespace

FrequencyResponse estimate_frequency_response(const Scenario& s, std::string_view controller,
                                              const FrequencyResponseOptions& o) {
  o.validate(s.simulation.period_s, s.simulation.u_sat_V);
  const std::unique_ptr<Controller> c = make_controller(s, controller);
  return estimate_frequency_response(s, *c, o);
}

FrequencyResponse estimate_frequency_response(const Scenario& s, Controller& controller,
                                              const FrequencyResponseOptions& o) {
  o.validate(s.simulation.period_s, s.simulation.u_sat_V);
  FrequencyResponse out;
  out.controller = controller.name();
  out.amplitude_V = o.amplitude_V;
  out.position_m = s.simulation.initial.y_m;
  const double decades = std::log10(o.to_Hz / o.from_Hz);
  const int points = std::max(1, static_cast<int>(std::ceil(decades * o.per_decade))) + 1;
  try {
    for (int i = 0; i < points; ++i) {
      const double f = o.from_Hz * std::pow(10.0, decades * i / std::max(1, points - 1));
      out.points.push_back(measure_frequency(s, controller, o, f));
      if (points == 1) break;
    }
    std::vector<LoopResponse> grid;
    for (const MeasuredResponse& p : out.points) grid.push_back(p.response);
    out.margins = margins_of(grid);
    if (!o.refine_margins) return out;
    // The grid's measured points on either side of f.
    auto bracket = [&](double f) {
      std::size_t i = 1;
      while (i + 1 < grid.size() && grid[i].f_Hz < f) ++i;
      return std::pair<const MeasuredResponse&, const MeasuredResponse&>{out.points[i - 1],
                                                                         out.points[i]};
    };
    LoopMargins& m = out.margins;
    if (std::isfinite(m.gain_crossover_Hz)) {
      const auto [a, b] = bracket(m.gain_crossover_Hz);
      const MeasuredResponse c = refine(s, controller, o, a, b, log_gain);
      m.gain_crossover_Hz = c.response.f_Hz;
      m.phase_margin_deg = std::arg(-c.response.loop) * 180.0 / M_PI;
    }
    if (std::isfinite(m.bandwidth_Hz) && m.bandwidth_Hz > grid.front().f_Hz) {
      const double t0 = std::abs(grid.front().complementary) / std::sqrt(2.0);
      const auto [a, b] = bracket(m.bandwidth_Hz);
      m.bandwidth_Hz = refine(s, controller, o, a, b, [t0](const LoopResponse& r) {
                         return std::log(std::abs(r.complementary) / t0);
                       }).response.f_Hz;
    }
    refine_peak_sensitivity(s, controller, o, grid, m);
    if (std::isfinite(m.phase_crossover_Hz)) {
      const auto [a, b] = bracket(m.phase_crossover_Hz);
      const MeasuredResponse c = refine(s, controller, o, a, b, phase_from_180);
      m.phase_crossover_Hz = c.response.f_Hz;
      m.gain_margin_dB = -20.0 * std::log10(std::abs(c.response.loop));
    }
  } catch (const std::runtime_error& e) {
    out.completed = false;
    out.failure = e.what();
  }
  return out;
}

}  // namespace hyservo

// The logs that `hyservo identify` reads and `hyservo excite` makes (identify.hpp).
#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <span>
#include <stdexcept>

#include "hyservo/core/random.hpp"
#include "hyservo/engine/detail/sensing.hpp"
#include "hyservo/engine/plant_model.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/data_file.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "identify_detail.hpp"
#include "injected.hpp"

namespace hyservo {

void MeasuredLog::validate() const {
  auto fail = [&](const std::string& what) { throw std::invalid_argument(source + ": " + what); };
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    fail("the sample period " + format_number(period_s) + " s is not positive");
  }
  if (u_V.size() != x1_m.size() || (!pL_Pa.empty() && pL_Pa.size() != u_V.size()) ||
      (!f_N.empty() && f_N.size() != u_V.size())) {
    fail("the columns have different lengths");
  }
  if (u_V.size() < kMinLogRows) {
    fail(std::to_string(u_V.size()) + " rows, expected at least " + std::to_string(kMinLogRows));
  }
  for (const std::vector<double>* c : {&u_V, &x1_m, &pL_Pa, &f_N}) {
    if (!std::all_of(c->begin(), c->end(), [](double v) { return std::isfinite(v); }))
      fail("a value is not finite");
  }
  const auto [lo, hi] = std::minmax_element(u_V.begin(), u_V.end());
  if (*lo == *hi) fail("u_V is constant (" + format_number(*lo) + " V): nothing excites the plant");
}

MeasuredLog read_log(const std::filesystem::path& path) {
  const DataColumns c = read_data_columns(path);
  auto column = [&](const char* name, bool required) {
    const std::vector<double>* v = c.find(name);
    if (!v && required) {
      throw std::invalid_argument(c.path + ": no column " + name +
                                  " (expected time_s, u_V, x1_m; optionally pL_Pa, f_N)");
    }
    return v ? *v : std::vector<double>{};
  };
  MeasuredLog log;
  log.source = c.path;
  const std::vector<double> t = column("time_s", true);
  try {
    log.period_s = uniform_step(t);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(c.path + ": " + e.what());
  }
  log.u_V = column("u_V", true);
  log.x1_m = column("x1_m", true);
  log.pL_Pa = column("pL_Pa", false);
  log.f_N = column("f_N", false);
  log.validate();
  return log;
}

void write_log_csv(std::ostream& os, const MeasuredLog& log, bool with_response) {
  const bool pL = with_response && !log.pL_Pa.empty(), f = with_response && !log.f_N.empty();
  os.precision(17);
  os << "time_s,u_V" << (with_response ? ",x1_m" : "") << (pL ? ",pL_Pa" : "") << (f ? ",f_N" : "")
     << "\n";
  for (std::size_t k = 0; k < log.u_V.size(); ++k) {
    os << static_cast<double>(k) * log.period_s << ',' << log.u_V[k];
    if (with_response) os << ',' << log.x1_m[k];
    if (pL) os << ',' << log.pL_Pa[k];
    if (f) os << ',' << log.f_N[k];
    os << '\n';
  }
}

MeasuredLog excitation_log(const Scenario& s, const std::vector<double>& u, std::string* failure,
                           bool loaded) {
  const PlantModel plant = make_plant(s);
  const std::unique_ptr<OpenLoopPlant> open =
      plant.open_loop(loaded ? s.disturbance : Disturbance{}, s.simulation);
  const SensorModel& sensors = s.simulation.sensors;
  const PhiloxRoundKeys keys = sensors.noise_keys();
  MeasuredLog log;
  log.source = "hyservo excite on " + s.name;
  log.period_s = s.simulation.period_s;
  for (std::size_t k = 0; k < u.size(); ++k) {
    Measurement m = open->measure(0.0);
    const double pL = m.pL_Pa;
    const std::array<double, 3> noise = sensors.noise(ziggurat_table(), keys, static_cast<long>(k));
    detail::apply_sensors(sensors, noise, m);
    log.u_V.push_back(u[k]);
    log.x1_m.push_back(m.x1_m);
    log.pL_Pa.push_back(pL);
    log.f_N.push_back(open->scenario_force_N());
    if (k + 1 < u.size() && !open->advance(u[k], 0.0)) {
      if (failure) *failure = open->failure();
      break;
    }
  }
  return log;
}

namespace {

// x1 (true), u (applied) and P_L of every recorded period.
class LogColumns final : public SeriesSink {
 public:
  std::vector<double> x1, u, pL;
  void begin(const std::vector<std::string>& names) override {
    auto index = [&](const char* n) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
    };
    ix_ = index("x1_m");
    iu_ = index("u_V");
    ip_ = index("pL_Pa");
  }
  void row(std::span<const double> v) override {
    x1.push_back(v[ix_]);
    u.push_back(v[iu_]);
    pL.push_back(v[ip_]);
  }
  void end(bool) override {}

 private:
  std::size_t ix_ = 0, iu_ = 0, ip_ = 0;
};

}  // namespace

MeasuredLog closed_loop_excitation_log(const Scenario& s, const std::string& controller,
                                       const std::vector<double>& w, std::string* failure) {
  const std::unique_ptr<Controller> c = make_controller(s, controller);
  detail::Injected injected(*c, w, s.simulation.u_sat_V);
  SimulationConfig cfg = s.simulation;
  cfg.record = true;
  cfg.record_every = 1;
  cfg.horizon_s = static_cast<double>(w.size() - 1) * cfg.period_s;
  LogColumns columns;
  const SimulationResult r =
      simulate(make_plant(s), s.nominal_parameters, injected,
               ConstantTrajectory{s.simulation.initial.y_m}, Disturbance{}, cfg, nullptr, &columns);
  if (!r.completed && failure) *failure = r.failure;
  const SensorModel& sensors = s.simulation.sensors;
  const PhiloxRoundKeys keys = sensors.noise_keys();
  MeasuredLog log;
  log.source = "hyservo excite --closed-loop " + controller + " on " + s.name;
  log.period_s = cfg.period_s;
  for (std::size_t k = 0; k < columns.x1.size(); ++k) {
    Measurement m{columns.x1[k], 0.0, 0.0};
    detail::apply_sensors(sensors, sensors.noise(ziggurat_table(), keys, static_cast<long>(k)), m);
    log.x1_m.push_back(m.x1_m);
  }
  log.u_V = std::move(columns.u);
  log.pL_Pa = std::move(columns.pL);
  log.f_N.assign(log.u_V.size(), 0.0);
  return log;
}

void IdentifyOptions::validate(double period_s) const {
  validate_fields("identify", *this, kIdentifyFields);
  if (filter_bandwidth_Hz > 0.25 / period_s) {
    throw std::invalid_argument(
        "identify filter_bandwidth_Hz = " + format_number(filter_bandwidth_Hz) +
        " is above 0.25 / T = " + format_number(0.25 / period_s) + " Hz for the log's period " +
        format_number(period_s) + " s");
  }
}

}  // namespace hyservo

#include "hyservo/engine/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace hyservo {
namespace {
// Calls work(from, to) on consecutive pieces of [0, count), on up to `threads` threads (pieces
// of at least 10 000). Every index is a pure function of itself, so the split changes no bit.
template <class Work>
void parallel_ranges(long count, int threads, Work work) {
  const long parts = std::clamp<long>(threads, 1, std::max<long>(1, count / 10000));
  std::vector<std::thread> helpers;
  for (long i = 1; i < parts; ++i) {
    helpers.emplace_back(work, count * i / parts, count * (i + 1) / parts);
  }
  work(0, count / parts);
  for (auto& h : helpers) h.join();
}

}  // namespace

int substeps_for_mode(double omega_rad_per_s, double period_s) noexcept {
  const double n = std::ceil(period_s * omega_rad_per_s / 0.05);
  if (!(n < 1e9)) return 1'000'000'000;  // an absurdly stiff (or NaN) mode: refused by the cap
  return n < 1.0 ? 1 : static_cast<int>(n);
}

int resolve_substeps(const SimulationConfig& config, double fastest_mode_rad_per_s) noexcept {
  return config.substeps > 0 ? config.substeps
                             : substeps_for_mode(fastest_mode_rad_per_s, config.period_s);
}

void SimulationConfig::validate() const {
  validate_fields("simulation", *this, kSimulationFields);
  if (horizon_s / period_s > 1e9) {
    throw std::invalid_argument("simulation horizon_s = " + format_number(horizon_s) +
                                " is out of range: expected at most 1e9 controller periods "
                                "(horizon_s / period_s)");
  }
  if (record_every < 1) {
    throw std::invalid_argument("simulation record_every = " + std::to_string(record_every) +
                                " is out of range: expected >= 1");
  }
  validate_fields("metrics", windows, kMetricWindowFields);
  // The sensors' fields but the seed: every 64-bit seed is valid (a study draws them), while the
  // key's range is what a scenario file, a TOML integer, can give.
  std::vector<FieldInfo> fields = field_infos(kSensorFields);
  std::vector<double> values = field_values(sensors, kSensorFields);
  const std::size_t seed = *field_index(fields, "seed");
  fields.erase(fields.begin() + static_cast<std::ptrdiff_t>(seed));
  values.erase(values.begin() + static_cast<std::ptrdiff_t>(seed));
  validate_values("sensors", fields, values);
}

const std::vector<double>& TimeSeries::signal(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return columns[i];
  }
  throw std::out_of_range("no signal named '" + name + "'");
}

bool TimeSeries::has(const std::string& name) const noexcept {
  return std::find(names.begin(), names.end(), name) != names.end();
}

namespace {

using V3 = std::array<double, 3>;

// M x, M given by its columns.
V3 times(const std::array<V3, 3>& M, const V3& x) {
  V3 y{0, 0, 0};
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t r = 0; r < 3; ++r) y[r] += M[i][r] * x[i];
  }
  return y;
}

// One RK4 substep of the plant from its parts, the period's map is composed of: T (columns: a
// homogeneous substep of e_i), c_u (a substep from 0 with u = 1) and c_0, c_m, c_1 (from 0 with
// f = 1 at the substep's start, middle and end).
struct SubstepMap {
  std::array<V3, 3> T;
  V3 cu, c0, cm, c1;

  V3 apply_T(const V3& x) const { return times(T, x); }
};

// The plant's affine pieces, read off its own derivative, through one RK4 substep of
// ż = A z + g(t) (g given at the three stage times) as plant code does it.
SubstepMap substep_map(const std::function<V3(const V3&, double, double)>& derivative, double h) {
  const V3 zero{0, 0, 0};
  auto substep = [&](const V3& x, double u, double f0, double fm, double f1, bool homogeneous) {
    auto d = [&](const V3& z, double uu, double ff) {
      return homogeneous ? derivative(z, 0.0, 0.0) : derivative(z, uu, ff);
    };
    auto add = [](const V3& a, const V3& k, double c) {
      return V3{a[0] + c * k[0], a[1] + c * k[1], a[2] + c * k[2]};
    };
    const V3 k1 = d(x, u, f0);
    const V3 k2 = d(add(x, k1, 0.5 * h), u, fm);
    const V3 k3 = d(add(x, k2, 0.5 * h), u, fm);
    const V3 k4 = d(add(x, k3, h), u, f1);
    V3 y;
    for (std::size_t i = 0; i < 3; ++i)
      y[i] = x[i] + h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    return y;
  };
  SubstepMap m;
  for (std::size_t i = 0; i < 3; ++i) {
    V3 e = zero;
    e[i] = 1.0;
    m.T[i] = substep(e, 0, 0, 0, 0, true);
  }
  m.cu = substep(zero, 1.0, 0, 0, 0, false);
  m.c0 = substep(zero, 0.0, 1.0, 0, 0, false);
  m.cm = substep(zero, 0.0, 0, 1.0, 0, false);
  m.c1 = substep(zero, 0.0, 0, 0, 1.0, false);
  return m;
}

// n substeps composed into x_{k+1} = Φ x_k + Γ u + Σ_j D_j f_j (Φ as columns).
struct PeriodMap {
  std::array<V3, 3> phi = {V3{1, 0, 0}, V3{0, 1, 0}, V3{0, 0, 1}};
  V3 gamma{0, 0, 0};
  std::vector<V3> D;
};

// Forward: each earlier contribution is carried through the later substeps by T (O(n²) vector
// products; the arithmetic every shipped plant's results were pinned with).
PeriodMap compose_forward(const SubstepMap& m, std::size_t n) {
  PeriodMap p;
  p.D.assign(2 * n + 1, V3{0, 0, 0});
  for (std::size_t st = 0; st < n; ++st) {
    for (auto& col : p.phi) col = m.apply_T(col);
    p.gamma = m.apply_T(p.gamma);
    for (auto& dj : p.D) dj = m.apply_T(dj);
    for (std::size_t r = 0; r < 3; ++r) {
      p.gamma[r] += m.cu[r];
      p.D[2 * st][r] += m.c0[r];
      p.D[2 * st + 1][r] += m.cm[r];
      p.D[2 * st + 2][r] += m.c1[r];
    }
  }
  return p;
}

// O(n): what substep st adds is carried by P = T^(n-1-st); walk st down from n - 1 with P ← P T.
// D_2st = P (c0 + T c1) for st > 0 (substep st − 1's end is substep st's start), D_0 = P c0,
// D_2st+1 = P cm, D_2n = c1; Γ = Σ P c_u; Φ = T^n.
PeriodMap compose_backward(const SubstepMap& m, std::size_t n) {
  PeriodMap p;
  p.D.assign(2 * n + 1, V3{0, 0, 0});
  std::array<V3, 3> P = p.phi;  // columns of T^(n-1-st), st = n − 1 first
  V3 c0_after_c1 = m.apply_T(m.c1);
  for (std::size_t r = 0; r < 3; ++r) c0_after_c1[r] += m.c0[r];
  p.D[2 * n] = m.c1;
  for (std::size_t st = n; st-- > 0;) {
    p.D[2 * st] = times(P, st > 0 ? c0_after_c1 : m.c0);
    p.D[2 * st + 1] = times(P, m.cm);
    const V3 g = times(P, m.cu);
    for (std::size_t r = 0; r < 3; ++r) p.gamma[r] += g[r];
    for (auto& col : P) col = m.apply_T(col);  // P ← T P (T commutes with its powers)
  }
  p.phi = P;  // T^n
  return p;
}

}  // namespace

LinearRk4Propagator::LinearRk4Propagator(
    const std::function<State(const State&, double, double)>& derivative, double h, int substeps)
    : n_(substeps), d_(static_cast<std::size_t>(3 * (2 * substeps + 1)), 0.0) {
  const SubstepMap m = substep_map(derivative, h);
  const auto n = static_cast<std::size_t>(substeps);
  const PeriodMap p =
      n <= kForwardCompositionSubsteps ? compose_forward(m, n) : compose_backward(m, n);
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t c = 0; c < 3; ++c) phi_[3 * r + c] = p.phi[c][r];
    gamma_[r] = p.gamma[r];
  }
  for (std::size_t j = 0; j < p.D.size(); ++j) {
    for (std::size_t r = 0; r < 3; ++r) d_[3 * j + r] = p.D[j][r];
  }
}

PrecomputedInputs precompute_force(const PrecomputedInputs& base, const Disturbance& disturbance,
                                   int substeps, int threads) {
  PrecomputedInputs p;
  p.period_s = base.period_s;
  p.periods = base.periods;
  p.substeps = substeps;
  p.reference = base.reference;
  p.reference_storage = base.reference_storage;
  if (disturbance.components().empty()) return p;
  // The periods whose stage times meet the support, chosen by the same test as
  // ClosedLoop::step, and their forces at the same stage times: t_k + j h/2, t_{k+1} last.
  const auto [begin, end] = disturbance.support();
  const double T = p.period_s;
  long first = -1, last = -2;
  for (long k = 0; k <= p.periods; ++k) {
    const double t = static_cast<double>(k) * T;
    if (detail::period_meets_support(t, T, {begin, end})) {
      if (first < 0) first = k;
      last = k;
    }
  }
  if (first < 0) return p;
  p.first_forced_period = first;
  p.last_forced_period = last;
  const std::size_t per = 2 * static_cast<std::size_t>(substeps);
  const double h = T / substeps;
  p.force_N.resize(static_cast<std::size_t>(last - first + 1) * per + 1);
  // Each period writes its stage times j < 2n; j = 2n is the next period's j = 0, the same
  // time (k + 1) T, so only the last period's end is written separately.
  parallel_ranges(last - first + 1, threads, [&](long from, long to) {
    for (long k = first + from; k < first + to; ++k) {
      for (std::size_t j = 0; j < per; ++j) {
        p.force_N[static_cast<std::size_t>(k - first) * per + j] =
            disturbance.force_N(detail::stage_time(k, j, per, T, h));
      }
    }
  });
  p.force_N.back() = disturbance.force_N(detail::stage_time(last, per, per, T, h));
  return p;
}

PrecomputedInputs with_sensor_noise(PrecomputedInputs base, const SensorModel& sensors,
                                    int threads) {
  if (sensors.noise_free()) return base;  // no noise: the loop draws only where it matters
  const ZigguratTable& table = ziggurat_table();
  const PhiloxRoundKeys keys = sensors.noise_keys();
  auto storage =
      std::make_shared<std::vector<double>>(3 * static_cast<std::size_t>(base.periods + 1));
  std::vector<double>& noise = *storage;
  parallel_ranges(base.periods + 1, threads, [&](long from, long to) {
    for (long k = from; k < to; ++k) {
      const std::array<double, 3> n = sensors.noise(table, keys, k);
      std::copy(n.begin(), n.end(), noise.begin() + 3 * k);
    }
  });
  base.sensor_noise = std::span<const double>(noise);
  base.sensor_noise_storage = std::move(storage);
  base.noise_sensors = sensors;
  return base;
}

std::size_t sensor_noise_bytes(const SimulationConfig& config) {
  if (config.sensors.noise_free()) return 0;
  const double periods = std::round(config.horizon_s / config.period_s) + 1.0;
  const double bytes = 3.0 * periods * static_cast<double>(sizeof(double));
  return bytes >= 1e18 ? std::size_t{1} << 60 : static_cast<std::size_t>(bytes);
}

std::size_t precomputed_inputs_bytes(const Disturbance& disturbance, const SimulationConfig& config,
                                     int substeps) {
  const double periods = std::round(config.horizon_s / config.period_s) + 1.0;
  double bytes = periods * static_cast<double>(sizeof(ReferenceSample));
  if (!disturbance.components().empty()) {
    bytes += (periods * 2.0 * std::max(substeps, 1) + 1.0) * static_cast<double>(sizeof(double));
  }
  return bytes >= 1e18 ? std::size_t{1} << 60 : static_cast<std::size_t>(bytes);
}

PrecomputedInputs precompute_inputs(const Trajectory& trajectory, const Disturbance& disturbance,
                                    const SimulationConfig& config, int substeps, int threads) {
  config.validate();
  PrecomputedInputs base;
  base.period_s = config.period_s;
  base.periods = std::lround(config.horizon_s / config.period_s);
  auto storage =
      std::make_shared<std::vector<ReferenceSample>>(static_cast<std::size_t>(base.periods + 1));
  std::vector<ReferenceSample>& ref = *storage;
  parallel_ranges(base.periods + 1, threads, [&](long from, long to) {
    for (long k = from; k < to; ++k) {
      ref[static_cast<std::size_t>(k)] =
          evaluate(trajectory, static_cast<double>(k) * config.period_s);
    }
  });
  base.reference = std::span<const ReferenceSample>(ref);
  base.reference_storage = std::move(storage);
  return precompute_force(base, disturbance, substeps, threads);
}

void check_substeps(const PlantModel& plant, const SimulationConfig& config) {
  const int n = plant.substeps(config);
  if (n <= kMaxSubsteps) return;
  throw std::invalid_argument(
      "the plant needs " + (n >= 1'000'000'000 ? std::string("more than 1e9") : std::to_string(n)) +
      " RK4 substeps per period T_s = " + format_number(config.period_s) + " s (at most " +
      std::to_string(kMaxSubsteps) + "): its fastest mode is too fast for the period (" +
      plant.stiffness_text() + "); a shorter period_s or a less stiff plant");
}

std::size_t recorded_samples(const SimulationConfig& config) noexcept {
  if (!config.record || config.record_every < 1) return 0;
  const long periods = std::lround(config.horizon_s / config.period_s);
  const long every = config.record_every;
  return static_cast<std::size_t>(periods / every + 1 + (periods % every != 0 ? 1 : 0));
}

std::size_t series_columns(const Controller& controller) noexcept {
  return detail::kFixedColumns + controller.internal_names().size();
}

SimulationResult simulate(const PlantModel& true_plant, const PlantParameters& nominal,
                          Controller& controller, const Trajectory& trajectory,
                          const Disturbance& disturbance, const SimulationConfig& config,
                          const PrecomputedInputs* pre, SeriesSink* sink) {
  config.validate();
  nominal.validate();
  check_substeps(true_plant, config);
  const int n = true_plant.substeps(config);
  const long periods = std::lround(config.horizon_s / config.period_s);
  if (pre && !pre->matches(config.period_s, periods, n)) {
    throw std::invalid_argument(
        "simulate: the precomputed inputs were built for other settings (period, horizon or "
        "substeps)");
  }
  if (pre && !pre->sensor_noise.empty() && !pre->noise_sensors.same_noise(config.sensors)) {
    throw std::invalid_argument(
        "simulate: the precomputed sensor noise was drawn for another seed or other standard "
        "deviations than simulation.sensors");
  }
  return true_plant.runner().run(nominal, controller, trajectory, disturbance, config, pre, sink);
}

}  // namespace hyservo

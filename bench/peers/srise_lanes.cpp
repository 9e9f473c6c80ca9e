// An experiment, not part of hyservo: L Monte Carlo samples of robust-case1 under SRISE advanced
// together in one loop (structure of arrays, plain loops over the lanes that GCC vectorises), to
// measure what the "several samples of one controller in SIMD lanes" would give before
// building it into run_montecarlo. Each lane reads its sample's own force and sensor-noise tables
// (with_sensor_noise) and its own folded plant map (extracted from LinearRk4Propagator exactly:
// its advance() of unit vectors); the reference and the gains are shared. It checks that every
// lane's max |z1| and final position are bitwise those of simulate() on the same sample, then
// times the lanes against the scalar runs (BM_Lanes, BM_Scalar; per_run = per sample):
//
//   g++ -O3 -std=gnu++20 -DNDEBUG -DLANES=4 -ffp-contract=off -DHYSERVO_SOURCE_DIR='"'$PWD'"' \
//       -I include -I build/release/generated/include bench/peers/srise_lanes.cpp \
//       -o /tmp/srise_lanes -L build/release -lhyservo -lbenchmark -lpthread \
//       -Wl,-rpath,$PWD/build/release && /tmp/srise_lanes --benchmark_repetitions=3
//
// (-ffp-contract=off: with FMA enabled GCC would fuse a·b + c and the lanes would no longer be
// the scalar path's arithmetic.) With -DLANE_CONTROLLER='"rise"' (or any registered controller)
// each lane calls its own Controller object's step() instead of the inlined SRISE arithmetic:
// the plant, noise and quantiser stay in lanes, the controller stays generic. Left out against the
// real loop: the full metrics, the fault checks, the stop flag, other controllers.
#include <benchmark/benchmark.h>
#include "hyservo/control/srise.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/studies/montecarlo.hpp"
using namespace hyservo;
static const Scenario& rc1() {
  static const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/robust-case1.toml");
  return s;
}
constexpr int L = LANES;
// The samples taken are those whose true plant needs this many RK4 substeps (robust-case1's
// default): a period's forces are then 2n + 1 stage values, 2n apart in a force table.
constexpr int kSubsteps = 4;
constexpr int kStages = 2 * kSubsteps + 1;
#ifdef LANE_CONTROLLER
constexpr const char* kController = LANE_CONTROLLER;
#else
constexpr const char* kController = "srise";
#endif
struct Lanes {
  std::vector<Scenario> samples;
  std::vector<PrecomputedInputs> inputs;
  std::vector<PlantModel> plants;
  alignas(64) double phi[9][L], gam[3][L];
  std::vector<std::array<double, L>> d;  // 3 (2n+1) rows
  PrecomputedInputs ref;
};
static Lanes& lanes() {
  static Lanes z = [] {
    Lanes z;
    const Scenario& s = rc1();
    SimulationConfig cfg = s.simulation;
    z.ref = precompute_inputs(s.trajectory, Disturbance{}, cfg, run_substeps(s));
    for (std::uint64_t i = 0; z.samples.size() < L; ++i) {
      Scenario x = apply_draw(s, draw_sample(s, 1, i));
      if (run_substeps(x) != kSubsteps) continue;
      z.samples.push_back(x);
    }
    z.d.resize(3 * kStages);
    for (int l = 0; l < L; ++l) {
      const Scenario& x = z.samples[l];
      z.plants.push_back(make_plant(x));
      z.inputs.push_back(with_sensor_noise(precompute_force(z.ref, x.disturbance, kSubsteps),
                                           x.simulation.sensors));
      const LinearValvePlant& p = *z.plants.back().as<LinearValvePlant>();
      LinearRk4Propagator P(p, x.simulation.period_s / kSubsteps, kSubsteps);
      for (int c = 0; c < 3; ++c) {
        std::array<double, 3> e{0, 0, 0};
        e[c] = 1;
        auto col = P.advance(e, 0.0, {});
        for (int r = 0; r < 3; ++r) z.phi[3 * r + c][l] = col[r];
      }
      auto g = P.advance(std::array<double, 3>{0, 0, 0}, 1.0, {});
      for (int r = 0; r < 3; ++r) z.gam[r][l] = g[r];
      for (int j = 0; j < kStages; ++j) {
        std::array<double, kStages> f{};
        f[j] = 1;
        auto dj = P.advance(std::array<double, 3>{0, 0, 0}, 0.0, std::span<const double>(f));
        for (int r = 0; r < 3; ++r) z.d[3 * j + r][l] = dj[r];
      }
    }
    return z;
  }();
  return z;
}
struct Out {
  double x[3][L];
  double maxe[L];
  double sse[L];
};
static Out run_lanes() {
  Lanes& z = lanes();
  const Scenario& s0 = z.samples[0];
  const SriseGains g = *srise_gains(s0);
  const Theta th = nominal_theta(s0);
  const double T = s0.simulation.period_s, usat = s0.simulation.u_sat_V;
  alignas(64) double y[L] = {}, v[L] = {}, pl[L] = {}, q[L] = {}, w[L] = {}, u[L] = {};
  alignas(64) double A[L], Bv[L], m[L], qres[L];
  const double* noise[L];
  const double* force[L];
  long first[L], last[L];
  for (int l = 0; l < L; ++l) {
    const PlantParameters& p = z.samples[l].true_parameters;
    A[l] = p.area_m2;
    Bv[l] = p.viscous_friction_N_s_per_m;
    m[l] = p.mass_kg;
    qres[l] = z.samples[l].simulation.sensors.position_resolution_m;
    noise[l] = z.inputs[l].sensor_noise.data();
    force[l] = z.inputs[l].force_N.data();
    first[l] = z.inputs[l].first_forced_period;
    last[l] = z.inputs[l].last_forced_period;
  }
#ifdef LANE_CONTROLLER
  std::vector<std::unique_ptr<Controller>> ctrl;
  for (int l = 0; l < L; ++l) {
    ctrl.push_back(make_controller(z.samples[l], LANE_CONTROLLER));
    ctrl.back()->reset();
  }
#endif
  Out o{};
  const long P = z.ref.periods;
  for (long k = 0; k <= P; ++k) {
    const ReferenceSample r = z.ref.reference[k];
    const double ff = feedforward_V(th, r);
    bool anyforced = false;
    alignas(64) double f0[L];
    for (int l = 0; l < L; ++l) {
      const bool fo = k >= first[l] && k <= last[l];
      anyforced |= fo;
      f0[l] = fo ? force[l][(k - first[l]) * (kStages - 1)] : 0.0;
    }
    for (int l = 0; l < L; ++l) {
      const double acc = (pl[l] * A[l] - Bv[l] * v[l] - f0[l]) / m[l];
      const double* nz = noise[l] + 3 * k;
      double x1 = y[l] + nz[0];
      x1 = qres[l] * detail::round_half_away(x1 / qres[l]);
      const double x2 = v[l] + nz[1];
      const double x3 = acc + nz[2];
#ifdef LANE_CONTROLLER
      Measurement meas{x1, x2, x3};
      meas.pL_Pa = pl[l];
      meas.u_applied_V = u[l];
      const double uc = ctrl[l]->step(meas, r);
#else
      const double z1 = x1 - r.x_m, dz1 = x2 - r.v_m_per_s, ddz1 = x3 - r.a_m_per_s2;
      const double z2 = dz1 + g.k1 * z1, dz2 = ddz1 + g.k1 * dz1;
      const double z3 = dz2 + g.k2 * z2 + q[l];
      const double uc = ff + g.gamma1 * w[l];
      q[l] += T * (-g.gamma1 * g.kr1 * z3 - g.kr2 * q[l]);
      const double sg = static_cast<double>(z3 > 0.0) - static_cast<double>(z3 < 0.0);
      w[l] += T * (-g.kr1 * g.k3 * z3 - g.beta * sg);
      q[l] = q[l] > 1.0 ? 1.0 : (q[l] < -1.0 ? -1.0 : q[l]);
      w[l] = w[l] > 1.0 ? 1.0 : (w[l] < -1.0 ? -1.0 : w[l]);
#endif
      u[l] = uc > usat ? usat : (uc < -usat ? -usat : uc);
      const double e = y[l] - r.x_m;
      o.maxe[l] = std::max(o.maxe[l], std::fabs(e));
      o.sse[l] += e * e;
    }
    if (k == P) break;
    for (int l = 0; l < L; ++l) {
      const double a = y[l], b = v[l], c = pl[l];
      y[l] = z.phi[0][l] * a + z.phi[1][l] * b + z.phi[2][l] * c + z.gam[0][l] * u[l];
      v[l] = z.phi[3][l] * a + z.phi[4][l] * b + z.phi[5][l] * c + z.gam[1][l] * u[l];
      pl[l] = z.phi[6][l] * a + z.phi[7][l] * b + z.phi[8][l] * c + z.gam[2][l] * u[l];
    }
    if (anyforced) {
      for (int l = 0; l < L; ++l) {
        if (!(k >= first[l] && k <= last[l])) continue;
        const double* f = force[l] + (k - first[l]) * (kStages - 1);
        for (int j = 0; j < kStages; ++j) {
          y[l] += z.d[3 * j][l] * f[j];
          v[l] += z.d[3 * j + 1][l] * f[j];
          pl[l] += z.d[3 * j + 2][l] * f[j];
        }
      }
    }
  }
  for (int l = 0; l < L; ++l) {
    o.x[0][l] = y[l];
    o.x[1][l] = v[l];
    o.x[2][l] = pl[l];
  }
  return o;
}
// Lane l's sample run by simulate(), as a Monte Carlo study runs it.
static SimulationResult scalar_run(int l, bool record) {
  const Lanes& z = lanes();
  const Scenario& x = z.samples[l];
  auto c = make_controller(x, kController);
  SimulationConfig cfg = x.simulation;
  cfg.record = record;
  return simulate(z.plants[l], x.nominal_parameters, *c, x.trajectory, x.disturbance, cfg,
                  &z.inputs[l]);
}
static benchmark::Counter per_sample(const benchmark::State& st) {
  return benchmark::Counter(L * static_cast<double>(st.iterations()),
                            benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
static void BM_Lanes(benchmark::State& st) {
  for (auto _ : st) {
    Out o = run_lanes();
    benchmark::DoNotOptimize(o);
  }
  st.counters["per_run"] = per_sample(st);
}
static void BM_Scalar(benchmark::State& st) {
  for (auto _ : st) {
    for (int l = 0; l < L; ++l)
      benchmark::DoNotOptimize(scalar_run(l, false).metrics.max_abs_error_m);
  }
  st.counters["per_run"] = per_sample(st);
}
BENCHMARK(BM_Lanes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scalar)->Unit(benchmark::kMillisecond);
int main(int argc, char** argv) {
  const Out o = run_lanes();
  int bad = 0;
  for (int l = 0; l < L; ++l) {
    const SimulationResult r = scalar_run(l, true);
    const double ye = r.series.columns[2].back();  // x1_m at the horizon
    const bool same = o.maxe[l] == r.metrics.max_abs_error_m && o.x[0][l] == ye;
    std::printf("lane %d: max|z1| lanes %.17g scalar %.17g  y_end %.17g vs %.17g %s\n", l,
                o.maxe[l], r.metrics.max_abs_error_m, o.x[0][l], ye, same ? "same" : "DIFF");
    bad += same ? 0 : 1;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return bad;
}

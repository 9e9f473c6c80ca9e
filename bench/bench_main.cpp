// hyservo benchmarks (Google Benchmark). Figures and the command that gives them: bench/README.md.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"

using namespace hyservo;

namespace {

const Scenario& case1() {
  static const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
  return s;
}

// Inputs that vary from step to step, so that nothing is folded away.
struct Inputs {
  std::array<Measurement, 1024> y;
  std::array<ReferenceSample, 1024> r;
  Inputs() {
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double t = static_cast<double>(i) * 2e-4;
      y[i] = Measurement{1e-4 * std::sin(7 * t), 1e-3 * std::cos(5 * t), 1e-2 * std::sin(3 * t)};
      r[i] = evaluate(SineRampTrajectory{}, 10.0 + t);
    }
  }
};
const Inputs& inputs() {
  static const Inputs in;
  return in;
}

template <class C, class G>
void controller_step(benchmark::State& state, const G& gains) {
  C c(nominal_theta(case1()), gains, 2e-4);
  c.reset();
  const Inputs& in = inputs();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.step(in.y[i], in.r[i]));
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_SriseStep(benchmark::State& state) {
  controller_step<SriseController>(state, *case1().srise);
}
void BM_RiseStep(benchmark::State& state) {
  controller_step<RiseController>(state, *case1().rise);
}
BENCHMARK(BM_SriseStep);
BENCHMARK(BM_RiseStep);

template <class Plant>
void plant_substep(benchmark::State& state) {
  PlantParameters p = case1().true_parameters;
  const Plant plant(p);
  const Disturbance& d = case1().disturbance;
  PlantState x{0.001, 0.01, 1e5};
  double t = 10.0;  // inside the disturbance window: the force is evaluated for real
  const double h = 5e-5;
  for (auto _ : state) {
    x = rk4_step(plant, x, 0.05, d, t, h);
    benchmark::DoNotOptimize(x);
    t += h;
    if (t > 11.9) t = 10.0;
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_Rk4SubstepLinear(benchmark::State& state) {
  plant_substep<LinearValvePlant>(state);
}
void BM_Rk4SubstepOrifice(benchmark::State& state) {
  plant_substep<OrificeValvePlant>(state);
}
BENCHMARK(BM_Rk4SubstepLinear);
BENCHMARK(BM_Rk4SubstepOrifice);

// One closed-loop period: reference lookup, force, measurement, controller, 4 RK4 substeps.
void BM_ClosedLoopPeriod(benchmark::State& state) {
  const Scenario& s = case1();
  const LinearValvePlant plant(s.true_parameters);
  SriseController c(nominal_theta(s), *s.srise, s.simulation.period_s);
  const SimulationConfig cfg = s.simulation;
  const PrecomputedInputs pre = precompute_inputs(s.trajectory, s.disturbance, cfg, 4);
  ClosedLoop<LinearValvePlant> loop(plant, s.nominal_parameters, c, s.trajectory, s.disturbance,
                                    cfg, &pre);
  for (auto _ : state) {
    if (loop.index() >= loop.periods()) loop.reset();
    benchmark::DoNotOptimize(loop.step());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClosedLoopPeriod);

// A whole consistent Case 1 run, 20 s = 100 000 periods, default substeps, no time series.
// `precomputed`: the reference and the force come from tables shared by a batch (built once,
// outside the timing); otherwise they are evaluated inside the run.
void whole_run(benchmark::State& state, const char* controller, bool precomputed, bool record) {
  const Scenario& s = case1();
  const PlantModel plant = make_plant(s);
  auto c = make_controller(s, controller);
  SimulationConfig cfg = s.simulation;
  cfg.record = record;
  const PrecomputedInputs pre = precompute_inputs(s.trajectory, s.disturbance, cfg, 4);
  for (auto _ : state) {
    const SimulationResult r = simulate(plant, s.nominal_parameters, *c, s.trajectory,
                                        s.disturbance, cfg, precomputed ? &pre : nullptr);
    benchmark::DoNotOptimize(r.metrics.max_abs_error_m);
  }
  const double periods = 100001.0 * static_cast<double>(state.iterations());
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(
      cfg.horizon_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["per_period"] =
      benchmark::Counter(periods, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
void BM_Case1Run_Srise(benchmark::State& s) {
  whole_run(s, "srise", true, false);
}
void BM_Case1Run_Rise(benchmark::State& s) {
  whole_run(s, "rise", true, false);
}
void BM_Case1Run_Srise_Evaluated(benchmark::State& s) {
  whole_run(s, "srise", false, false);
}
void BM_Case1Run_Srise_RecordEveryPeriod(benchmark::State& s) {
  whole_run(s, "srise", true, true);
}
BENCHMARK(BM_Case1Run_Srise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Case1Run_Rise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Case1Run_Srise_Evaluated)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Case1Run_Srise_RecordEveryPeriod)->Unit(benchmark::kMillisecond);

// Writing a full-rate run's CSV (100 001 rows, 12 columns) to text.
void BM_Case1Csv(benchmark::State& state) {
  const Scenario& s = case1();
  auto c = make_controller(s, "srise");
  const SimulationResult r =
      simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation);
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string csv = to_csv(r.series);
    bytes = csv.size();
    benchmark::DoNotOptimize(csv.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes) * state.iterations());
}
BENCHMARK(BM_Case1Csv)->Unit(benchmark::kMillisecond);

// A batch of 1000 consistent Case 1 runs (SRISE; 1000 masses), on 1 and 2 threads: the
// scaling target is >= 1.9x on 2 threads.
// Consistent Case 1 with `count` masses evenly spread over 25–35 kg.
std::vector<Scenario> mass_grid(int count) {
  const std::string path = std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml";
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  std::vector<Scenario> scenarios;
  const std::string axis = "plant.mass_kg=25:35:" + std::to_string(count);
  for (const auto& v : grid_variants({parse_grid_axis(axis)})) {
    scenarios.push_back(parse_scenario(text.str(), path, v));
  }
  return scenarios;
}

void BM_Batch1000(benchmark::State& state) {
  const std::vector<Scenario> scenarios = mass_grid(1000);
  const std::vector<std::string> ctrls{"srise"};
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto runs = run_batch(scenarios, ctrls, threads);
    benchmark::DoNotOptimize(runs.data());
  }
  state.counters["runs_per_s"] = benchmark::Counter(
      1000.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Batch1000)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The 2-thread speed-up measured in pairs: each iteration times the same 200-run batch on 1 and
// then on 2 threads, back to back, so that a noisy neighbour hits both; `speedup` is the ratio
// (its median over repetitions is the figure to quote).
void BM_BatchSpeedup(benchmark::State& state) {
  const std::vector<Scenario> scenarios = mass_grid(200);
  const std::vector<std::string> ctrls{"srise"};
  double ratio_sum = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(run_batch(scenarios, ctrls, 1).data());
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(run_batch(scenarios, ctrls, 2).data());
    const auto t2 = std::chrono::steady_clock::now();
    ratio_sum += std::chrono::duration<double>(t1 - t0).count() /
                 std::chrono::duration<double>(t2 - t1).count();
  }
  state.counters["speedup"] = ratio_sum / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BatchSpeedup)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();

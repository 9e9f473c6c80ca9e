// The Monte Carlo benchmarks (issue: a study run as cheap as a nominal run): a study's
// throughput, one run of it, one sample of it, and the sensor noise. Figures: bench/README.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "nominal_run.hpp"

using namespace hyservo;

namespace {

// A counter that reads as the time per one of `items` (period, run) over the timed loop.
benchmark::Counter time_per(double items) {
  return benchmark::Counter(items, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

const Scenario& robust_case1() {
  static const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/robust-case1.toml");
  return s;
}

// A Monte Carlo study as `hyservo montecarlo` runs it: robust-case1 (uncertain plant, disturbance
// family, sensor noise), 100 samples x every controller the scenario defines (6) = 600 full 20 s
// runs, on 1 and 2 threads: the study's throughput.
void BM_BatchMonteCarlo(benchmark::State& state) {
  const Scenario& s = robust_case1();
  MonteCarloSettings m;
  m.samples = 100;
  m.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(run_montecarlo(s, m).runs.data());
  const double runs = 100.0 * static_cast<double>(s.controllers.size());
  state.counters["runs_per_s"] = benchmark::Counter(runs * static_cast<double>(state.iterations()),
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BatchMonteCarlo)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One run of the robustness study on its own, as `hyservo run --sample K` replays it (a study runs
// its runs in groups instead: BM_MonteCarloTogether): sample 0's plant, disturbance and sensor
// noise drawn in the loop, SRISE, the reference table shared and the sample's own force table; to
// compare with BM_Case1Run_Srise (the same loop without the uncertainty and sensors).
// Arg: 1 the study's sensors, 0 none, 2 the noise without the encoder's quantisation, 3 the
// quantisation without noise.
void BM_MonteCarloRun(benchmark::State& state) {
  const Scenario sample = apply_draw(robust_case1(), draw_sample(robust_case1(), 1, 0));
  const PlantModel plant = make_plant(sample);
  auto c = make_controller(sample, "srise");
  SimulationConfig cfg = sample.simulation;
  cfg.record = false;
  if (state.range(0) == 0) cfg.sensors = SensorModel{};
  if (state.range(0) == 2) cfg.sensors.position_resolution_m = 0;
  if (state.range(0) == 3) {
    cfg.sensors.position_noise_m = 0;
    cfg.sensors.velocity_noise_m_per_s = 0;
    cfg.sensors.acceleration_noise_m_per_s2 = 0;
  }
  const int n = plant.substeps(cfg);
  const PrecomputedInputs pre = precompute_inputs(sample.trajectory, sample.disturbance, cfg, n);
  for (auto _ : state) {
    const SimulationResult r = simulate(plant, sample.nominal_parameters, *c, sample.trajectory,
                                        sample.disturbance, cfg, &pre);
    benchmark::DoNotOptimize(r.metrics.max_abs_error_m);
  }
  state.counters["per_period"] = time_per(100001.0 * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_MonteCarloRun)->Arg(1)->Arg(0)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

// The sensor noise of one period: three Gaussians from the Philox stream of that period, as the
// closed loop draws them (counter-based: a fresh stream per period).
void BM_SensorNoisePeriod(benchmark::State& state) {
  const ZigguratTable& t = ziggurat_table();
  std::uint64_t k = 0;
  for (auto _ : state) {
    CounterStream words(12345, RandomStream::sensor_noise, k++);
    benchmark::DoNotOptimize(standard_normal(t, words));
    benchmark::DoNotOptimize(standard_normal(t, words));
    benchmark::DoNotOptimize(standard_normal(t, words));
  }
  state.SetItemsProcessed(3 * state.iterations());
}
BENCHMARK(BM_SensorNoisePeriod);

// The same three Gaussians as the closed loop and the lanes draw them: the stream's round keys
// computed once, then first_three_normals() each period (SensorModel::noise with its keys).
void BM_SensorNoisePeriodKeys(benchmark::State& state) {
  const ZigguratTable& t = ziggurat_table();
  const PhiloxRoundKeys keys =
      philox_round_keys({12345, static_cast<std::uint64_t>(RandomStream::sensor_noise)});
  std::uint64_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(first_three_normals(t, keys, k++));
  state.SetItemsProcessed(3 * state.iterations());
}
BENCHMARK(BM_SensorNoisePeriodKeys);

// What they replaced: three std::normal_distribution draws on std::mt19937_64 (libstdc++).
void BM_SensorNoisePeriodStd(benchmark::State& state) {
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(normal(rng));
    benchmark::DoNotOptimize(normal(rng));
    benchmark::DoNotOptimize(normal(rng));
  }
  state.SetItemsProcessed(3 * state.iterations());
}
BENCHMARK(BM_SensorNoisePeriodStd);

// The study's reference table, as run_montecarlo builds it once for all samples.
const PrecomputedInputs& study_reference() {
  static const PrecomputedInputs reference =
      precompute_inputs(robust_case1().trajectory, Disturbance{}, robust_case1().simulation,
                        run_substeps(robust_case1()));
  return reference;
}

// The study's controllers in the benchmarks below.
constexpr std::array<const char*, 3> kNominalSet{"srise", "rise", "pid"};

// One sample of the robustness study run sample by sample with three controllers, as
// run_montecarlo runs a plant model that does not run together: the sample's draw applied, its
// force table (its own window) and its sensor noise table (shared by its controllers), then
// SRISE, RISE and PID over 20 s; the reference table is the study's, built once outside the
// timing. per_run = the sample's time / 3, to compare with BM_MonteCarloTogether.
void BM_MonteCarloSample(benchmark::State& state) {
  const Scenario& s = robust_case1();
  const PrecomputedInputs& reference = study_reference();
  std::uint64_t index = 0;
  for (auto _ : state) {
    const Scenario sample = apply_draw(s, draw_sample(s, 1, index++ % 16));
    const int n = run_substeps(sample);
    const PrecomputedInputs inputs = with_sensor_noise(
        precompute_force(reference, sample.disturbance, n), sample.simulation.sensors);
    SimulationConfig run_cfg = sample.simulation;
    run_cfg.record = false;
    const PlantModel plant = make_plant(sample);
    for (const char* controller : kNominalSet) {
      auto c = make_controller(sample, controller);
      const SimulationResult r = simulate(plant, sample.nominal_parameters, *c, sample.trajectory,
                                          sample.disturbance, run_cfg, &inputs);
      benchmark::DoNotOptimize(r.metrics.max_abs_error_m);
    }
  }
  state.counters["per_run"] = time_per(3.0 * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_MonteCarloSample)->Unit(benchmark::kMillisecond);

// `samples` samples of the robustness study (indices index, index + 1, ... mod 16) advanced
// together (simulate_together), each under three controllers (SRISE, RISE and PID unless told),
// as run_montecarlo runs a group: the draws applied, the plants and controllers built, the
// reference table the study's.
void run_study_group(std::size_t samples, std::uint64_t& index,
                     const std::array<const char*, 3>& set = kNominalSet) {
  const Scenario& s = robust_case1();
  std::vector<Scenario> drawn;
  std::vector<PlantModel> plants;
  std::vector<std::unique_ptr<Controller>> owned;
  std::vector<Controller*> controllers;
  std::vector<TogetherSample> group;
  for (std::size_t i = 0; i < samples; ++i) {
    drawn.push_back(apply_draw(s, draw_sample(s, 1, index++ % 16)));
    drawn.back().simulation.record = false;
  }
  for (const Scenario& x : drawn) {
    plants.push_back(make_plant(x));
    for (const char* controller : set) {
      owned.push_back(make_controller(x, controller));
      controllers.push_back(owned.back().get());
    }
  }
  for (std::size_t i = 0; i < samples; ++i) {
    group.push_back(TogetherSample{&plants[i], &drawn[i].nominal_parameters, &drawn[i].disturbance,
                                   drawn[i].simulation,
                                   std::span<Controller* const>(controllers).subspan(3 * i, 3)});
  }
  benchmark::DoNotOptimize(simulate_together(group, s.trajectory, &study_reference()).data());
}

// Arg samples of the study advanced together (run_study_group). per_run = the group's time /
// (3 samples).
void BM_MonteCarloTogether(benchmark::State& state) {
  const auto samples = static_cast<std::size_t>(state.range(0));
  std::uint64_t index = 0;
  for (auto _ : state) run_study_group(samples, index);
  state.counters["per_run"] =
      time_per(3.0 * static_cast<double>(samples) * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_MonteCarloTogether)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

// The must-hold in one benchmark: a run of the study as run_montecarlo runs it (a group of
// 8 samples x 3 controllers, per run) against a nominal run (BM_Case1Run_Srise's: consistent Case
// 1, SRISE, shared input tables), timed alternately five times, the fastest of each kept (the
// machine is shared). ratio = study run / nominal run.
void BM_MonteCarloStudyRunRatio(benchmark::State& state) {
  const hyservo::bench::NominalRun nominal("srise");
  auto seconds_of = [](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::uint64_t index = 0;
  double study_s = 0, nominal_s = 0, ratio_sum = 0;
  for (auto _ : state) {
    double best_study = 1e300, best_nominal = 1e300;
    for (int round = 0; round < 5; ++round) {
      best_study = std::min(best_study, seconds_of([&] { run_study_group(8, index); }) / 24.0);
      best_nominal = std::min(best_nominal,
                              seconds_of([&] {
                                for (int i = 0; i < 24; ++i) {
                                  benchmark::DoNotOptimize(nominal.run().metrics.max_abs_error_m);
                                }
                              }) / 24.0);
    }
    study_s += best_study;
    nominal_s += best_nominal;
    ratio_sum += best_study / best_nominal;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["study_run_ms"] = 1e3 * study_s / n;
  state.counters["nominal_run_ms"] = 1e3 * nominal_s / n;
  state.counters["ratio"] = ratio_sum / n;
}
// A study group of ARC, ADRC and RISE-AW against one of SRISE, RISE and PID (8 samples each),
// alternated five times, the fastest of each kept: ratio = the first's time / the second's.
void BM_MonteCarloControllerSetRatio(benchmark::State& state) {
  auto seconds_of = [](auto&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const std::array<const char*, 3> others{"arc", "adrc", "rise_aw"};
  std::uint64_t index = 0, other_index = 0;
  double ratio_sum = 0;
  for (auto _ : state) {
    double best = 1e300, best_other = 1e300;
    for (int round = 0; round < 5; ++round) {
      best = std::min(best, seconds_of([&] { run_study_group(8, index); }));
      best_other =
          std::min(best_other, seconds_of([&] { run_study_group(8, other_index, others); }));
    }
    ratio_sum += best_other / best;
  }
  state.counters["ratio"] = ratio_sum / static_cast<double>(state.iterations());
}
BENCHMARK(BM_MonteCarloControllerSetRatio)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

BENCHMARK(BM_MonteCarloStudyRunRatio)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

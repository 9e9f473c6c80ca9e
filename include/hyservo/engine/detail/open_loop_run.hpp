// OpenLoopPlant for one plant model type (open_loop.hpp): the integration of ClosedLoop::step
// without the controller. Used through PlantModel::open_loop (simulator.hpp).
#pragma once

#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "hyservo/core/disturbance.hpp"
#include "hyservo/engine/detail/sensing.hpp"
#include "hyservo/engine/open_loop.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/rk4.hpp"

namespace hyservo::detail {

template <PlantConcept Plant>
class OpenLoopOf final : public OpenLoopPlant {
 public:
  OpenLoopOf(const Plant& plant, Disturbance disturbance, const SimulationConfig& config)
      : plant_(plant),
        disturbance_(std::move(disturbance)),
        config_(config),
        substeps_(resolve_substeps(config, plant.fastest_mode_rad_per_s())),
        h_(config.period_s / substeps_),
        support_(disturbance_.support()),
        forces_(static_cast<std::size_t>(2 * substeps_ + 1)) {
    if constexpr (kFoldPeriods) propagator_.emplace(plant_, h_, substeps_);
    reset();
  }

  void reset() noexcept override {
    x_ = plant_.state_from(config_.initial);
    k_ = 0;
    u_ = 0.0;
    failure_ = "";
  }

  bool advance(double u_V, double external_force_N) noexcept override {
    const double t = static_cast<double>(k_) * config_.period_s;
    // As ClosedLoop::step: a period outside the scenario force's support has none.
    const bool scenario_forced =
        !disturbance_.components().empty() && period_meets_support(t, config_.period_s, support_);
    const bool forced = scenario_forced || external_force_N != 0.0;
    if (forced) {
      const std::size_t last = forces_.size() - 1;
      for (std::size_t j = 0; j <= last; ++j) {
        const double tj = stage_time(k_, j, last, config_.period_s, h_);
        forces_[j] = (scenario_forced ? disturbance_.force_N(tj) : 0.0) + external_force_N;
      }
    }
    const std::span<const double> forces =
        forced ? std::span<const double>(forces_) : std::span<const double>();
    State x = x_;
    if constexpr (kFoldPeriods) {
      x = propagator_->advance(x, u_V, forces);
    } else {
      for (int s = 0; s < substeps_; ++s) {
        const std::size_t j = 2 * static_cast<std::size_t>(s);
        x = rk4_step(plant_, x, u_V, forced ? forces[j] : 0.0, forced ? forces[j + 1] : 0.0,
                     forced ? forces[j + 2] : 0.0, t + s * h_, h_);
      }
    }
    if (!all_finite(x)) {
      failure_ = "the plant state is not finite after this period";
      return false;
    }
    if constexpr (requires { plant_.within_envelope(x); }) {
      if (!plant_.within_envelope(x)) {
        failure_ = "a chamber pressure leaves (P_r, P_s) in this period (Assumption 1)";
        return false;
      }
    }
    x_ = x;
    ++k_;
    u_ = u_V;
    return true;
  }

  Measurement measure(double external_force_N) const noexcept override {
    return measurement_of(plant_.outputs(x_),
                          plant_.acceleration(x_, scenario_force_N() + external_force_N), u_);
  }
  double scenario_force_N() const noexcept override {
    return disturbance_.force_N(static_cast<double>(k_) * config_.period_s);
  }
  long period_index() const noexcept override { return k_; }
  double period_s() const noexcept override { return config_.period_s; }
  int substeps() const noexcept override { return substeps_; }
  const char* failure() const noexcept override { return failure_; }

 private:
  using State = typename Plant::State;
  static constexpr bool kFoldPeriods = is_affine_plant<Plant>() && Plant::kStates == 3;
  Plant plant_;
  Disturbance disturbance_;
  SimulationConfig config_;
  int substeps_;
  double h_;
  std::pair<double, double> support_;
  std::vector<double> forces_;
  std::optional<LinearRk4Propagator> propagator_;
  State x_{};
  long k_ = 0;
  double u_ = 0.0;
  const char* failure_ = "";
};

}  // namespace hyservo::detail

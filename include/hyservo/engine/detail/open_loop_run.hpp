// OpenLoopPlant for one plant model type (open_loop.hpp): the period loop's integration
// without the controller. Used through PlantModel::open_loop (simulator.hpp).
#pragma once

#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "hyservo/core/disturbance.hpp"
#include "hyservo/engine/detail/period_loop.hpp"
#include "hyservo/engine/detail/sensing.hpp"
#include "hyservo/engine/open_loop.hpp"
#include "hyservo/engine/simulation_config.hpp"

namespace hyservo::detail {

template <PlantConcept Plant>
class OpenLoopOf final : public OpenLoopPlant {
 public:
  OpenLoopOf(const Plant& plant, Disturbance disturbance, const SimulationConfig& config)
      : plant_(plant),
        disturbance_(std::move(disturbance)),
        config_(config),
        sample_(plant_, plant_.parameters(), disturbance_, config_,
                resolve_substeps(config_, plant_.fastest_mode_rad_per_s()), nullptr),
        forces_(static_cast<std::size_t>(2 * sample_.substeps + 1)) {
    reset();
  }
  OpenLoopOf(const OpenLoopOf&) = delete;  // sample_ points into this object
  OpenLoopOf& operator=(const OpenLoopOf&) = delete;

  void reset() noexcept override {
    x_ = plant_.state_from(config_.initial);
    k_ = 0;
    u_ = 0.0;
    failure_ = "";
  }

  // The period loop's integration and checks (period_loop.hpp), the external force added to the
  // scenario's at every stage time.
  bool advance(double u_V, double external_force_N) noexcept override {
    const double t = static_cast<double>(k_) * config_.period_s;
    // As the period loop: a period outside the scenario force's support has none.
    const bool scenario_forced =
        sample_.forced_ever && period_meets_support(t, config_.period_s, sample_.support);
    const bool forced = scenario_forced || external_force_N != 0.0;
    if (forced) {
      const std::size_t last = forces_.size() - 1;
      for (std::size_t j = 0; j <= last; ++j) {
        const double tj = stage_time(k_, j, last, config_.period_s, sample_.h);
        forces_[j] = (scenario_forced ? disturbance_.force_N(tj) : 0.0) + external_force_N;
      }
    }
    State x = x_;
    switch (advance_state(sample_, x, u_V, forced ? forces_ : std::span<const double>(), t)) {
      case Fault::none:
        break;
      case Fault::pressure_envelope:
        failure_ = "a chamber pressure leaves (P_r, P_s) in this period (Assumption 1)";
        return false;
      default:
        failure_ = "the plant state is not finite after this period";
        return false;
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
  int substeps() const noexcept override { return sample_.substeps; }
  const char* failure() const noexcept override { return failure_; }

 private:
  using State = typename Plant::State;
  Plant plant_;
  Disturbance disturbance_;
  SimulationConfig config_;
  Sample<Plant> sample_;        // the plant's integration as the period loop does it
  std::vector<double> forces_;  // this period's stage forces
  State x_{};
  long k_ = 0;
  double u_ = 0.0;
  const char* failure_ = "";
};

}  // namespace hyservo::detail

// PlantModel, the type-erased plant model simulate() runs, and the runner behind it that compiles
// the closed loop, the open loop and simulate_together()'s lanes for each plant type.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>

#include "hyservo/engine/detail/closed_loop_run.hpp"
#include "hyservo/engine/detail/open_loop_run.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/engine/together.hpp"

namespace hyservo {

namespace detail {
/// A plant model behind PlantModel: its closed loop compiled for its type.
class PlantRunner {
 public:
  virtual ~PlantRunner() = default;
  virtual const char* name() const noexcept = 0;
  virtual const PlantParameters& parameters() const noexcept = 0;
  virtual std::size_t state_size() const noexcept = 0;
  /// The RK4 substeps a run with `config` uses: config.substeps, or from the fastest mode.
  virtual int substeps(const SimulationConfig& config) const noexcept = 0;
  /// What sets the fastest mode the substeps resolve, for messages.
  virtual std::string stiffness_text() const = 0;
  virtual SimulationResult run(const PlantParameters& nominal, Controller& controller,
                               const Trajectory& trajectory, const Disturbance& disturbance,
                               const SimulationConfig& config, const PrecomputedInputs* pre,
                               SeriesSink* sink) const = 0;
  /// ẏ, ÿ, Ṗ_L at (y, ẏ, P_L) for a plant whose state is exactly that (three states), else
  /// nothing: the theory checks reconstruct Δ of (7) from it.
  virtual std::optional<PlantDerivative> design_derivative(const PlantState& x, double u_V,
                                                           double f_N) const noexcept = 0;
  virtual std::unique_ptr<OpenLoopPlant> open_loop(const Disturbance& disturbance,
                                                   const SimulationConfig& config) const = 0;
  /// simulate_together()'s group for samples of this model (closed_loop_run.hpp); false when a
  /// sample's plant is another model.
  virtual bool run_together(std::span<const TogetherSample> samples, const Trajectory& trajectory,
                            std::span<const ReferenceSample> reference,
                            std::span<SimulationResult> results) const = 0;
  virtual bool runs_together() const noexcept = 0;
};

template <PlantConcept P>
class PlantRunnerOf final : public PlantRunner {
 public:
  explicit PlantRunnerOf(P plant) : plant_(std::move(plant)) {}
  const P& plant() const noexcept { return plant_; }
  const char* name() const noexcept override { return P::kModelName; }
  const PlantParameters& parameters() const noexcept override { return plant_.parameters(); }
  std::size_t state_size() const noexcept override { return P::kStates; }
  int substeps(const SimulationConfig& c) const noexcept override {
    return resolve_substeps(c, plant_.fastest_mode_rad_per_s());
  }
  std::string stiffness_text() const override {
    if constexpr (requires { plant_.stiffness_text(); }) {
      return plant_.stiffness_text();
    } else {
      return plant_stiffness_text(plant_.parameters());
    }
  }
  SimulationResult run(const PlantParameters& nominal, Controller& controller,
                       const Trajectory& trajectory, const Disturbance& disturbance,
                       const SimulationConfig& config, const PrecomputedInputs* pre,
                       SeriesSink* sink) const override {
    return run_closed_loop(plant_, nominal, controller, trajectory, disturbance, config, pre, sink);
  }
  std::optional<PlantDerivative> design_derivative(const PlantState& x, double u_V,
                                                   double f_N) const noexcept override {
    if constexpr (P::kStates == 3) {
      const typename P::State d = plant_.derivative(plant_.state_from(x), u_V, f_N, 0.0);
      return PlantDerivative{d[0], d[1], d[2]};
    } else {
      return std::nullopt;
    }
  }
  std::unique_ptr<OpenLoopPlant> open_loop(const Disturbance& disturbance,
                                           const SimulationConfig& config) const override {
    return std::make_unique<OpenLoopOf<P>>(plant_, disturbance, config);
  }
  bool run_together(std::span<const TogetherSample> samples, const Trajectory& trajectory,
                    std::span<const ReferenceSample> reference,
                    std::span<SimulationResult> results) const override;
  bool runs_together() const noexcept override { return kRunsTogether<P>; }

 private:
  P plant_;
};
}  // namespace detail

/// Any plant model (PlantConcept), immutable and cheap to copy (shared): what make_plant()
/// returns, what the plant registry's factories build, what simulate() runs.
class PlantModel {
 public:
  template <PlantConcept P>
  PlantModel(P plant)  // NOLINT(google-explicit-constructor): a plant is a plant model
      : impl_(std::make_shared<const detail::PlantRunnerOf<P>>(std::move(plant))) {}
  const char* name() const noexcept { return impl_->name(); }
  const PlantParameters& parameters() const noexcept { return impl_->parameters(); }
  std::size_t state_size() const noexcept { return impl_->state_size(); }
  int substeps(const SimulationConfig& config) const noexcept { return impl_->substeps(config); }
  /// The plant's time scales and what sets them ("omega_h = … from bulk_modulus_Pa = …", the
  /// actuator options' and a model's own), for messages.
  std::string stiffness_text() const { return impl_->stiffness_text(); }
  /// The model as its own type, or nullptr if it is another.
  template <PlantConcept P>
  const P* as() const noexcept {
    const auto* r = dynamic_cast<const detail::PlantRunnerOf<P>*>(impl_.get());
    return r ? &r->plant() : nullptr;
  }
  const detail::PlantRunner& runner() const noexcept { return *impl_; }
  /// Whether simulate_together() advances samples of this model together (an affine model of
  /// three states: the linear one) rather than one by one.
  bool runs_together() const noexcept { return impl_->runs_together(); }
  /// The plant alone, advanced period by period (open_loop.hpp), with `disturbance` as the
  /// scenario's force and config's period, substeps and initial state.
  std::unique_ptr<OpenLoopPlant> open_loop(const Disturbance& disturbance,
                                           const SimulationConfig& config) const {
    return impl_->open_loop(disturbance, config);
  }

 private:
  std::shared_ptr<const detail::PlantRunner> impl_;
};

}  // namespace hyservo

namespace hyservo::detail {

// simulate_together() for samples whose plants are all P and that record no series (false
// otherwise): one group, the controllers of a slot stepped as lanes where their type offers them.
template <PlantConcept P>
bool run_lanes(std::span<const TogetherSample> specs, const Trajectory& trajectory,
               std::span<const ReferenceSample> reference, std::span<SimulationResult> results) {
  Group<P> g;
  g.samples.reserve(specs.size());
  for (const TogetherSample& spec : specs) {
    const P* p = spec.plant->template as<P>();
    if (p == nullptr || spec.config.record) return false;
    add_sample(g, *p, *spec.nominal, *spec.disturbance, spec.config,
               resolve_substeps(spec.config, p->fastest_mode_rad_per_s()), spec.controllers);
  }
  finish_group(g, true);
  run_group(g, trajectory, reference, results);
  return true;
}

template <PlantConcept P>
bool PlantRunnerOf<P>::run_together(std::span<const TogetherSample> samples,
                                    const Trajectory& trajectory,
                                    std::span<const ReferenceSample> reference,
                                    std::span<SimulationResult> results) const {
  return run_lanes<P>(samples, trajectory, reference, results);
}

}  // namespace hyservo::detail

// Classical Runge–Kutta (RK4) for any plant model, and the affine plant's RK4 folded into one map
// per controller period. Included by simulator.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "hyservo/core/disturbance.hpp"
#include "hyservo/model/plant.hpp"

namespace hyservo {

/// One classical RK4 step of any plant model (any state size) with u held and the force given
/// at the stage times t, t + h/2, t + h.
template <PlantConcept Plant>
typename Plant::State rk4_step(const Plant& plant, const typename Plant::State& x, double u_V,
                               double f0_N, double fm_N, double f1_N, double t_s,
                               double h_s) noexcept {
  using State = typename Plant::State;
  auto add = [](const State& s, const State& d, double c) {
    State out;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = s[i] + c * d[i];
    return out;
  };
  const State k1 = plant.derivative(x, u_V, f0_N, t_s);
  const State k2 = plant.derivative(add(x, k1, 0.5 * h_s), u_V, fm_N, t_s + 0.5 * h_s);
  const State k3 = plant.derivative(add(x, k2, 0.5 * h_s), u_V, fm_N, t_s + 0.5 * h_s);
  const State k4 = plant.derivative(add(x, k3, h_s), u_V, f1_N, t_s + h_s);
  const double c = h_s / 6.0;
  State y;
  for (std::size_t i = 0; i < y.size(); ++i) {
    y[i] = x[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  return y;
}

/// The same in the (y, ẏ, P_L) coordinates of the three-state plants.
template <PlantConcept Plant>
requires(Plant::kStates == 3) PlantState
    rk4_step(const Plant& plant, const PlantState& x, double u_V, double f0_N, double fm_N,
             double f1_N, double t_s, double h_s)
noexcept {
  return plant.outputs(rk4_step(plant, plant.state_from(x), u_V, f0_N, fm_N, f1_N, t_s, h_s)).state;
}

/// The same with the force evaluated from a disturbance.
template <PlantConcept Plant>
requires(Plant::kStates == 3) PlantState
    rk4_step(const Plant& plant, const PlantState& x, double u_V, const Disturbance& dist,
             double t_s, double h_s)
noexcept {
  return rk4_step(plant, x, u_V, dist.evaluate(t_s).f_N, dist.evaluate(t_s + 0.5 * h_s).f_N,
                  dist.evaluate(t_s + h_s).f_N, t_s, h_s);
}

/// n RK4 substeps of the linear plant over one period, as one affine map. The linear plant is
/// ẋ = A x + b_u u + b_f f(t), and RK4 applied to it is linear in (x, u, f at the stage times):
/// one substep is x⁺ = T x + c_u u + c_0 f(t) + c_m f(t + h/2) + c_1 f(t + h) with
/// T = I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24, and n of them compose to
///   x_{k+1} = Φ x_k + Γ u + Σ_{j=0}^{2n} D_j f(t_k + j h/2).
/// Φ, Γ, D_j are built by running the RK4 stages themselves on unit vectors, so this is RK4
/// exactly, only with the arithmetic regrouped (tests/test_simulator.cpp: a whole run agrees
/// with stage-by-stage RK4 to 1e-12 relative). It costs ~3n+12 multiply-adds a period instead
/// of 16n derivative evaluations.
/// Up to this many substeps Φ, Γ, D_j are composed forward, substep by substep (O(n²), the
/// arithmetic the shipped results are pinned with); above it by powers of T walked backwards
/// (O(n): a plant at the 10 000-substep cap builds in microseconds instead of seconds). The two
/// agree to rounding (Rk4.PropagatorAboveTheForwardLimitMatchesStageByStageRk4).
inline constexpr std::size_t kForwardCompositionSubsteps = 32;

class LinearRk4Propagator {
 public:
  using State = std::array<double, 3>;
  /// `derivative(x, u, f)`: an affine plant's ẋ (its time argument is not used: affine plants
  /// are time invariant).
  LinearRk4Propagator(const std::function<State(const State&, double, double)>& derivative,
                      double substep_s, int substeps);
  template <PlantConcept Plant>
  requires(Plant::kStates == 3)
      LinearRk4Propagator(const Plant& plant, double substep_s, int substeps)
      : LinearRk4Propagator(
            [&plant](const State& x, double u, double f) { return plant.derivative(x, u, f, 0.0); },
            substep_s, substeps) {}
  int substeps() const noexcept { return n_; }
  State advance(const State& x, double u_V, std::span<const double> f) const noexcept {
    const auto& P = phi_;
    State y{P[0] * x[0] + P[1] * x[1] + P[2] * x[2] + gamma_[0] * u_V,
            P[3] * x[0] + P[4] * x[1] + P[5] * x[2] + gamma_[1] * u_V,
            P[6] * x[0] + P[7] * x[1] + P[8] * x[2] + gamma_[2] * u_V};
    for (std::size_t j = 0; j < f.size(); ++j) {
      y[0] += d_[3 * j] * f[j];
      y[1] += d_[3 * j + 1] * f[j];
      y[2] += d_[3 * j + 2] * f[j];
    }
    return y;
  }
  /// `f` holds the force at t_k + j h/2, j = 0 … 2n (empty when the force is identically zero).
  PlantState advance(const PlantState& x, double u_V, std::span<const double> f) const noexcept {
    const auto& P = phi_;
    PlantState y{P[0] * x.y_m + P[1] * x.v_m_per_s + P[2] * x.pL_Pa + gamma_[0] * u_V,
                 P[3] * x.y_m + P[4] * x.v_m_per_s + P[5] * x.pL_Pa + gamma_[1] * u_V,
                 P[6] * x.y_m + P[7] * x.v_m_per_s + P[8] * x.pL_Pa + gamma_[2] * u_V};
    for (std::size_t j = 0; j < f.size(); ++j) {
      y.y_m += d_[3 * j] * f[j];
      y.v_m_per_s += d_[3 * j + 1] * f[j];
      y.pL_Pa += d_[3 * j + 2] * f[j];
    }
    return y;
  }

 private:
  int n_;
  std::array<double, 9> phi_{};
  std::array<double, 3> gamma_{};
  std::vector<double> d_;  // 3 (2n + 1)
};

}  // namespace hyservo

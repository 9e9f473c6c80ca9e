// Helpers shared by the built-in controllers (not installed).
#pragma once

#include <bit>
#include <cmath>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyservo/controller.hpp"
#include "hyservo/fields.hpp"

namespace hyservo::detail {

inline void require_period(double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("controller period_s = " + format_number(period_s) +
                                " is out of range: expected > 0");
  }
}

// Projection of a tanh coordinate onto [−1, 1]; returns true when it was active.
inline bool project_unit(double& x) noexcept {
  if (x > 1.0) {
    x = 1.0;
    return true;
  }
  if (x < -1.0) {
    x = -1.0;
    return true;
  }
  return false;
}

// Two doubles in one vector (GCC's and Clang's vector extensions: SSE2 on x86-64), for
// controllers stepped two lanes at a time: each operation gives each lane the scalar operation's
// IEEE result, so a lane written in step()'s order of operations has step()'s numbers bit for bit.
using Pair = double __attribute__((vector_size(16)));

// Where `mask` (a comparison of Pairs) is set, a; elsewhere b.
template <class Mask>
inline Pair select(Mask mask, Pair a, Pair b) noexcept {
  return std::bit_cast<Pair>((mask & std::bit_cast<Mask>(a)) | (~mask & std::bit_cast<Mask>(b)));
}

// gain · sign(x), sign(x) = (x > 0) − (x < 0), on both lanes, for gains > 0, bit for bit (gain · 1
// = gain, gain · (−1) = −gain, gain · (±0 or NaN's 0) = +0), without the product: the comparisons'
// masks (exclusive) keep gain and −gain, and their union is the one kept, or +0 — two compares,
// two ands and an or deep.
inline Pair times_sign(Pair gain, Pair x) noexcept {
  using Mask = decltype(Pair{} < Pair{});
  const Pair zero = {0.0, 0.0};
  return std::bit_cast<Pair>(((x > zero) & std::bit_cast<Mask>(gain)) |
                             ((x < zero) & std::bit_cast<Mask>(-gain)));
}

// times_sign() of one gain > 0 and x. Without branches: under sensor noise the sign of an error is
// a coin toss for the predictor, and GCC 12 compiles the scalar comparisons to a branch on x > 0
// (a misprediction every other period of a noisy run: a noisy SRISE run 17 % slower); and short,
// because it lies on the period's critical path (a longer form cost a noise-free run 5 %).
inline double times_sign(double gain, double x) noexcept {
  return times_sign(Pair{gain, gain}, Pair{x, x})[0];
}

// ż2 + k2 z2 from the measured states and the reference (z3 without SRISE's filter term; RISE's
// z3), shared by SRISE and RISE.
inline double unfiltered_z3(double k1, double k2, const Measurement& y,
                            const ReferenceSample& r) noexcept {
  const double z1 = y.x1_m - r.x_m;
  const double dz1 = y.x2_m_per_s - r.v_m_per_s;
  const double ddz1 = y.x3_m_per_s2 - r.a_m_per_s2;
  const double z2 = dz1 + k1 * z1;
  const double dz2 = ddz1 + k1 * dz1;
  return dz2 + k2 * z2;
}

// project_unit() on both lanes (NaN kept, as there); the mask is set where it was active.
inline auto project_unit(Pair& x) noexcept {
  const Pair one = {1.0, 1.0};
  const Pair minus_one = {-1.0, -1.0};
  const auto above = x > one;
  const auto below = x < minus_one;
  x = select(above, one, select(below, minus_one, x));
  return above | below;
}

// unfiltered_z3() and feedforward_V() on two lanes, in their order of operations.
inline Pair unfiltered_z3(Pair k1, Pair k2, const Measurement& ya, const Measurement& yb,
                          const ReferenceSample& r) noexcept {
  const Pair z1 = Pair{ya.x1_m, yb.x1_m} - r.x_m;
  const Pair dz1 = Pair{ya.x2_m_per_s, yb.x2_m_per_s} - r.v_m_per_s;
  const Pair ddz1 = Pair{ya.x3_m_per_s2, yb.x3_m_per_s2} - r.a_m_per_s2;
  const Pair z2 = dz1 + k1 * z1;
  const Pair dz2 = ddz1 + k1 * dz1;
  return dz2 + k2 * z2;
}
inline Pair feedforward_V(Pair theta1, Pair theta2, Pair theta3,
                          const ReferenceSample& r) noexcept {
  return theta1 * r.j_m_per_s3 + theta2 * r.v_m_per_s + theta3 * r.a_m_per_s2;
}

// Controllers of the final class C stepped two lanes at a time (ControllerLanes). Law, a friend
// of C, writes C::step() once more on Pairs, operation for operation in its order, so that each
// lane's numbers are its own step()'s bit for bit: Law::coefficients(a, b) gathers a pair's
// constants once, Law::step(coefficients, a, b, y_a, y_b, r) steps both (their states stay in
// the controllers) and gives both commands. An odd last lane is stepped by C::step itself.
template <class C, class Law>
class PairLanes final : public DispatchedLanes<PairLanes<C, Law>> {
 public:
  explicit PairLanes(std::vector<C*> lanes) : lanes_(std::move(lanes)) {
    for (std::size_t i = 0; i + 1 < lanes_.size(); i += 2) {
      pairs_.push_back(Law::coefficients(*lanes_[i], *lanes_[i + 1]));
    }
  }

 private:
  friend class DispatchedLanes<PairLanes<C, Law>>;
  // The lanes' step, inlined into both copies of DispatchedLanes::step (Law::step is
  // always_inline too, for the same reason).
  [[gnu::always_inline]] void step_here(std::span<const Measurement> y, const ReferenceSample& r,
                                        std::span<double> u_cmd) noexcept {
    const ReferenceSample reference = r;  // a copy the lanes' stores cannot alias
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const std::size_t i = 2 * p;
      const Pair u = Law::step(pairs_[p], *lanes_[i], *lanes_[i + 1], y[i], y[i + 1], reference);
      u_cmd[i] = u[0];
      u_cmd[i + 1] = u[1];
    }
    if (lanes_.size() % 2 != 0) {
      u_cmd[lanes_.size() - 1] = lanes_.back()->C::step(y.back(), reference);
    }
  }

  std::vector<C*> lanes_;
  std::vector<typename Law::Coefficients> pairs_;
};

// PairLanes<C, Law> of `group`, or nullptr when a controller of it is not a C.
template <class C, class Law>
std::unique_ptr<ControllerLanes> pair_lanes(std::span<Controller* const> group) {
  std::vector<C*> lanes = controllers_of<C>(group);
  if (lanes.empty()) return nullptr;
  return std::make_unique<PairLanes<C, Law>>(std::move(lanes));
}

}  // namespace hyservo::detail

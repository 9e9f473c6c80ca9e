// A controller's law written once, over the number it computes with: `double` for one run's
// step(), `Pair` (two doubles in one vector register) for two runs of a Monte Carlo study at
// once. Both are the same source, so a lane's numbers are its step()'s bit for bit by
// construction: every operation on a Pair gives each lane the IEEE result of the same operation
// on doubles (no operation is fused: -ffp-contract=off), and branches are written as select().
//
// A law is a class template Law<T> with
//   struct Params  (the constants: gains, nominal model, period; each member a T or
//                   std::array<T, N>, listed by `static constexpr void each(F&& f, S&... s)`),
//   struct State   (what the law advances, listed the same way),
//   static T step(const Params&, State&, const MeasurementOf<T>&, const ReferenceSample&) noexcept.
// A controller derives from LawController<Law>, which gives step(), reset() and lanes()
// (examples/custom-controller/ shows one in a plugin; tests/test_contracts.cpp checks the lanes of
// every registered controller against its step()).
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "hyservo/control/controller.hpp"

namespace hyservo {

/// Two doubles in one vector (GCC's and Clang's vector extensions: SSE2 on x86-64).
using Pair = double __attribute__((vector_size(16)));
/// What a comparison of Pairs gives: all bits set in a lane where it holds.
using PairMask = decltype(Pair{} < Pair{});

namespace law {

/// The mask type of a comparison of T: bool for double, PairMask for Pair.
template <class T>
using Mask = decltype(T{} < T{});

/// x in every lane.
template <class T>
inline T splat(double x) noexcept {
  if constexpr (std::is_same_v<T, double>) {
    return x;
  } else {
    return T{x, x};
  }
}

/// Where `mask` holds, a; elsewhere b. On doubles a branch, expected not taken: the laws' masks
/// (a first step, a hold, a clamp) seldom hold and do not change from period to period, so the
/// branch is predicted, and a blend instead would put the mask's comparison on a state's
/// recurrence (RISE's integral through u). What flips at random (a sign) is written without
/// select (times_sign).
inline double select(bool mask, double a, double b) noexcept {
  if (__builtin_expect(mask, 0)) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    asm("" : "+x"(a));  // no instruction; keeps GCC from turning the branch into a blend
#endif
    return a;
  }
  return b;
}
inline Pair select(PairMask mask, Pair a, Pair b) noexcept {
  return std::bit_cast<Pair>((mask & std::bit_cast<PairMask>(a)) |
                             (~mask & std::bit_cast<PairMask>(b)));
}

/// Both masks; either mask.
inline bool both(bool a, bool b) noexcept {
  return a && b;
}
inline PairMask both(PairMask a, PairMask b) noexcept {
  return a & b;
}
inline bool either(bool a, bool b) noexcept {
  return a || b;
}
inline PairMask either(PairMask a, PairMask b) noexcept {
  return a | b;
}

/// 1 where `mask` holds, else 0 (to count events in a state of T).
template <class T>
inline T one_where(Mask<T> mask) noexcept {
  return select(mask, splat<T>(1.0), splat<T>(0.0));
}

/// gain · sign(x), sign(x) = (x > 0) − (x < 0), for gains > 0, bit for bit (gain · 1 = gain,
/// gain · (−1) = −gain, gain · (±0 or NaN's 0) = +0), without the product and without a branch
/// (under sensor noise the sign of an error is a coin toss for a branch predictor): the masks of
/// the two comparisons keep gain and −gain.
inline Pair times_sign(Pair gain, Pair x) noexcept {
  const Pair zero = {0.0, 0.0};
  return std::bit_cast<Pair>(((x > zero) & std::bit_cast<PairMask>(gain)) |
                             ((x < zero) & std::bit_cast<PairMask>(-gain)));
}
inline double times_sign(double gain, double x) noexcept {
  return times_sign(Pair{gain, gain}, Pair{x, x})[0];
}

/// std::clamp(x, low, high): low where x < low, else high where high < x, else x (NaN kept).
template <class T>
inline T clamp(T x, T low, T high) noexcept {
  return select(x < low, low, select(high < x, high, x));
}

/// Projection of a tanh coordinate onto [−1, 1] (NaN kept); the mask holds where it was active.
/// On a double by branches (the projection is seldom active, so they are predicted well, and
/// masks would lengthen the period's critical path), on a Pair by masks: the same values.
template <class T>
inline Mask<T> project_unit(T& x) noexcept {
  if constexpr (std::is_same_v<T, double>) {
    if (x > 1.0) {
      x = 1.0;
      return true;
    }
    if (x < -1.0) {
      x = -1.0;
      return true;
    }
    return false;
  } else {
    const T one = splat<T>(1.0);
    const T minus_one = splat<T>(-1.0);
    const Mask<T> above = x > one;
    const Mask<T> below = x < minus_one;
    x = select(above, one, select(below, minus_one, x));
    return either(above, below);
  }
}

}  // namespace law

/// The measurement of two runs, as Measurement holds one run's.
struct PairMeasurement {
  Pair x1_m, x2_m_per_s, x3_m_per_s2, pL_Pa, p1_Pa, p2_Pa, u_applied_V;
};
inline PairMeasurement pair_of(const Measurement& a, const Measurement& b) noexcept {
  return {Pair{a.x1_m, b.x1_m},
          Pair{a.x2_m_per_s, b.x2_m_per_s},
          Pair{a.x3_m_per_s2, b.x3_m_per_s2},
          Pair{a.pL_Pa, b.pL_Pa},
          Pair{a.p1_Pa, b.p1_Pa},
          Pair{a.p2_Pa, b.p2_Pa},
          Pair{a.u_applied_V, b.u_applied_V}};
}

/// The measurement a law over T takes: Measurement for double, PairMeasurement for Pair.
template <class T>
using MeasurementOf = std::conditional_t<std::is_same_v<T, double>, Measurement, PairMeasurement>;

/// ż2 + k2 z2 from the measured states and the reference (z3 without SRISE's filter term; RISE's
/// z3): z1 = x1 − x1d, z2 = ż1 + k1 z1, ż2 = z̈1 + k1 ż1.
template <class T>
inline T unfiltered_z3(T k1, T k2, const MeasurementOf<T>& y, const ReferenceSample& r) noexcept {
  const T z1 = y.x1_m - r.x_m;
  const T dz1 = y.x2_m_per_s - r.v_m_per_s;
  const T ddz1 = y.x3_m_per_s2 - r.a_m_per_s2;
  const T z2 = dz1 + k1 * z1;
  const T dz2 = ddz1 + k1 * dz1;
  return dz2 + k2 * z2;
}

template <template <class> class Law>
class LawLanes;

/// A controller whose step() is Law<double>::step on its parameters and state. step() is final, so
/// that the lanes (Law<Pair>, LawLanes) stand for it in every class derived from this one.
template <template <class> class Law>
class LawController : public Controller {
 public:
  using Params = typename Law<double>::Params;
  using State = typename Law<double>::State;

  double step(const Measurement& y, const ReferenceSample& r) noexcept final {
    return Law<double>::step(params_, state_, y, r);
  }
  /// Back to the state given at construction.
  void reset() noexcept final { state_ = initial_; }
  /// Two runs at a time through Law<Pair> (an odd last one through step()).
  std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const final;

  const Params& params() const noexcept { return params_; }
  const State& state() const noexcept { return state_; }

  /// Law<double>::step differentiated by central differences in each state and measured input
  /// (law_linearisation()); a law with a term that has no derivative at zero declares
  /// `static const char* leave_out_discontinuities(Params&)`, which switches it off and names it.
  std::optional<LinearisedController> linearised(const Measurement& at,
                                                 const ReferenceSample& reference) const override;

 protected:
  LawController(const Params& params, const State& initial) noexcept
      : params_(params), initial_(initial), state_(initial) {}

 private:
  friend class LawLanes<Law>;
  Params params_;
  State initial_;
  State state_;
};

namespace detail {
// Copies between one Pair member and the same member of two runs' structs (each() visits them).
struct ToPair {
  void operator()(Pair& p, const double& a, const double& b) const noexcept { p = Pair{a, b}; }
  template <std::size_t N>
  void operator()(std::array<Pair, N>& p, const std::array<double, N>& a,
                  const std::array<double, N>& b) const noexcept {
    for (std::size_t i = 0; i < N; ++i) (*this)(p[i], a[i], b[i]);
  }
};
struct FromPair {
  void operator()(const Pair& p, double& a, double& b) const noexcept {
    a = p[0];
    b = p[1];
  }
  template <std::size_t N>
  void operator()(const std::array<Pair, N>& p, std::array<double, N>& a,
                  std::array<double, N>& b) const noexcept {
    for (std::size_t i = 0; i < N; ++i) (*this)(p[i], a[i], b[i]);
  }
};
// How many doubles each() visits in S: a member left out of each() makes it smaller than S.
template <class S>
constexpr std::size_t doubles_listed() {
  std::size_t n = 0;
  S s{};
  S::each(
      [&n]<class M>(M&) {
        if constexpr (std::is_same_v<M, double>) {
          ++n;
        } else {
          n += std::tuple_size_v<M>;
        }
      },
      s);
  return n;
}
}  // namespace detail

/// Controllers of one law stepped two at a time: each pair's parameters gathered once, its state
/// gathered from and written back to the two controllers every period (keeping the pairs'
/// states in the lanes instead was measured: more instructions).
template <template <class> class Law>
class LawLanes final : public ControllerLanes {
  using Scalar = Law<double>;
  using Vector = Law<Pair>;
  static_assert(detail::doubles_listed<typename Scalar::Params>() * sizeof(double) ==
                    sizeof(typename Scalar::Params),
                "Params::each must visit every member");
  static_assert(detail::doubles_listed<typename Scalar::State>() * sizeof(double) ==
                    sizeof(typename Scalar::State),
                "State::each must visit every member");

 public:
  explicit LawLanes(std::vector<LawController<Law>*> lanes) : lanes_(std::move(lanes)) {
    for (std::size_t i = 0; i + 1 < lanes_.size(); i += 2) {
      typename Vector::Params p;
      Vector::Params::each(detail::ToPair{}, p, lanes_[i]->params_, lanes_[i + 1]->params_);
      pairs_.push_back(p);
    }
  }

  void step(std::span<const Measurement> y, const ReferenceSample& r,
            std::span<double> u_cmd) noexcept override {
    const ReferenceSample reference = r;  // a copy the lanes' stores cannot alias
    for (std::size_t p = 0; p < pairs_.size(); ++p) {
      const std::size_t i = 2 * p;
      LawController<Law>& a = *lanes_[i];
      LawController<Law>& b = *lanes_[i + 1];
      typename Vector::State s;
      Vector::State::each(detail::ToPair{}, s, a.state_, b.state_);
      const Pair u = Vector::step(pairs_[p], s, pair_of(y[i], y[i + 1]), reference);
      Vector::State::each(detail::FromPair{}, s, a.state_, b.state_);
      u_cmd[i] = u[0];
      u_cmd[i + 1] = u[1];
    }
    if (lanes_.size() % 2 != 0) {
      u_cmd[lanes_.size() - 1] = lanes_.back()->LawController<Law>::step(y.back(), reference);
    }
  }

 private:
  std::vector<LawController<Law>*> lanes_;
  std::vector<typename Vector::Params> pairs_;
};

namespace detail {
// The doubles of a law's struct, in each()'s order, read or written through visit(i, f).
template <class S>
struct Doubles {
  template <class F>
  static void visit(S& s, F&& f) {
    std::size_t i = 0;
    S::each(
        [&]<class M>(M& m) {
          if constexpr (std::is_same_v<M, double>) {
            f(i++, m);
          } else {
            for (double& x : m) f(i++, x);
          }
        },
        s);
  }
};
}  // namespace detail

template <template <class> class Law>
std::optional<LinearisedController> LawController<Law>::linearised(
    const Measurement& at, const ReferenceSample& reference) const {
  Params p = params_;
  LinearisedController lin;
  if constexpr (requires { Law<double>::leave_out_discontinuities(p); }) {
    lin.left_out = Law<double>::leave_out_discontinuities(p);
  }
  State s0 = initial_;
  for (int i = 0; i < 2; ++i) Law<double>::step(p, s0, at, reference);
  const std::size_t n = detail::doubles_listed<State>();
  constexpr std::size_t m = LinearisedController::kInputs;
  lin.states = n;
  lin.A.assign(n * n, 0.0);
  lin.B.assign(n * m, 0.0);
  lin.C.assign(n, 0.0);
  lin.D.assign(m, 0.0);
  // One step from s0 and `at` with input j (a state, then a measured input) moved by `by`:
  // the next state's doubles and the command.
  auto step_moved = [&](std::size_t j, double by, std::vector<double>& next) {
    State s = s0;
    Measurement y = at;
    if (j < n) {
      detail::Doubles<State>::visit(s, [&](std::size_t i, double& x) { x += i == j ? by : 0.0; });
    } else {
      double* inputs[m] = {&y.x1_m, &y.x2_m_per_s, &y.x3_m_per_s2, &y.pL_Pa, &y.u_applied_V};
      *inputs[j - n] += by;
    }
    const double c = Law<double>::step(p, s, y, reference);
    next.assign(n, 0.0);
    detail::Doubles<State>::visit(s, [&](std::size_t i, double& x) { next[i] = x; });
    return c;
  };
  // Steps small against each input's scale (m, m/s, m/s², Pa, V); the built-in laws are affine
  // near a resting operating point, where any step inside the region gives the same slope.
  constexpr double kInputStep[m] = {1e-9, 1e-8, 1e-6, 1e-2, 1e-9};
  std::vector<double> up, down, base;
  detail::Doubles<State>::visit(s0, [&](std::size_t, double& x) { base.push_back(x); });
  for (std::size_t j = 0; j < n + m; ++j) {
    const double h = j < n ? 1e-9 * std::max(1.0, std::fabs(base[j])) : kInputStep[j - n];
    const double c_up = step_moved(j, h, up);
    const double c_down = step_moved(j, -h, down);
    const double dc = (c_up - c_down) / (2.0 * h);
    if (j < n) {
      lin.C[j] = dc;
    } else {
      lin.D[j - n] = dc;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double d = (up[i] - down[i]) / (2.0 * h);
      if (j < n) {
        lin.A[i * n + j] = d;
      } else {
        lin.B[i * m + (j - n)] = d;
      }
    }
  }
  return lin;
}

template <template <class> class Law>
std::unique_ptr<ControllerLanes> LawController<Law>::lanes(
    std::span<Controller* const> group) const {
  std::vector<LawController<Law>*> lanes;
  lanes.reserve(group.size());
  for (Controller* c : group) {
    auto* typed = dynamic_cast<LawController<Law>*>(c);
    if (typed == nullptr) return nullptr;
    lanes.push_back(typed);
  }
  return std::make_unique<LawLanes<Law>>(std::move(lanes));
}

}  // namespace hyservo

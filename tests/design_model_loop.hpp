// The design model (7) integrated on its own, θ1 ẋ3 = u − θ2 x2 − θ3 x3 + Δ(t), for the tests of
// ARC, ADRC and RISE-AW (test_arc.cpp, test_literature_controllers.cpp): the true θ and the true
// lumped disturbance are then known exactly.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "hyservo/hyservo.hpp"

namespace hyservo::test {

inline constexpr double kPeriod = 2e-4;
// θn of the consistent benchmark (hyservo check scenarios/consistent-case1.toml).
inline const Theta kNominal{1.6320512266550308e-06, 1.6189292067422265, 0.0007342863642873388};

struct DesignModelLoop {
  Theta theta = kNominal;
  std::function<double(double)> delta_V = [](double) { return 0.0; };
  std::function<ReferenceSample(double)> reference = [](double) { return ReferenceSample{}; };
  double u_sat_V = 1e9;
  std::function<void(Measurement&)> sensor = [](Measurement&) {};

  double period_s = kPeriod;
  std::array<double, 3> x{0.0, 0.0, 0.0};
  double t = 0.0, u_applied = 0.0, u_cmd = 0.0;

  std::array<double, 3> derivative(const std::array<double, 3>& s, double time, double u) const {
    return {s[1], s[2],
            (u - theta.theta2 * s[1] - theta.theta3 * s[2] + delta_V(time)) / theta.theta1};
  }
  // One controller period: measure, step, clip, then RK4 with the input held (8 substeps).
  void period(Controller& c) {
    Measurement y{x[0], x[1], x[2]};
    y.u_applied_V = u_applied;
    sensor(y);
    u_cmd = c.step(y, reference(t));
    u_applied = std::clamp(u_cmd, -u_sat_V, u_sat_V);
    const int n = 8;
    const double h = period_s / n;
    for (int i = 0; i < n; ++i) {
      const double ti = t + i * h;
      auto add = [](const std::array<double, 3>& a, const std::array<double, 3>& b, double k) {
        return std::array<double, 3>{a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]};
      };
      const auto k1 = derivative(x, ti, u_applied);
      const auto k2 = derivative(add(x, k1, h / 2), ti + h / 2, u_applied);
      const auto k3 = derivative(add(x, k2, h / 2), ti + h / 2, u_applied);
      const auto k4 = derivative(add(x, k3, h), ti + h, u_applied);
      for (int j = 0; j < 3; ++j) x[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
    }
    t += period_s;
  }
};

// Two sines: persistently exciting for (x⃛d, ẋd, ẍd, −1).
inline ReferenceSample two_sines(double t) {
  const double a1 = 0.01, w1 = 2.0, a2 = 0.004, w2 = 7.0;
  return {a1 * std::sin(w1 * t) + a2 * std::sin(w2 * t),
          a1 * w1 * std::cos(w1 * t) + a2 * w2 * std::cos(w2 * t),
          -a1 * w1 * w1 * std::sin(w1 * t) - a2 * w2 * w2 * std::sin(w2 * t),
          -a1 * w1 * w1 * w1 * std::cos(w1 * t) - a2 * w2 * w2 * w2 * std::cos(w2 * t)};
}

}  // namespace hyservo::test

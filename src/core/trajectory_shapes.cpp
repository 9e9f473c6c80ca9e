// The set-point and test-signal references: step, square, chirp, multisine (trajectory.hpp).
#include <cmath>

#include "hyservo/core/trajectory.hpp"

namespace hyservo {
namespace {

// from + (to − from) s(τ), τ = (t − t0) / T: one smoothstep edge and its time derivatives.
ReferenceSample edge(double from, double to, double t0, double T, double t) noexcept {
  const Smoothstep7 s = smoothstep7((t - t0) / T);
  const double d = to - from, inv_T = 1.0 / T;
  return {from + d * s.s, d * s.ds * inv_T, d * s.d2s * inv_T * inv_T,
          d * s.d3s * inv_T * inv_T * inv_T};
}

// offset + a sin φ from φ and its first three time derivatives.
ReferenceSample sine_of_phase(double a, double offset, double p0, double p1, double p2,
                              double p3) noexcept {
  const double s = std::sin(p0), c = std::cos(p0);
  return {offset + a * s, a * c * p1, a * (c * p2 - s * p1 * p1),
          a * (c * p3 - 3.0 * s * p1 * p2 - c * p1 * p1 * p1)};
}

}  // namespace

ReferenceSample StepTrajectory::evaluate(double t) const noexcept {
  return edge(initial_m, final_m, start_s, transition_s, t);
}

ReferenceSample SquareTrajectory::evaluate(double t) const noexcept {
  double tp = std::fmod(t, period_s);
  if (tp < 0.0) tp += period_s;
  const double half = 0.5 * period_s;
  return tp < half ? edge(low_m, high_m, 0.0, transition_s, tp)
                   : edge(high_m, low_m, half, transition_s, tp);
}

ReferenceSample ChirpTrajectory::evaluate(double t) const noexcept {
  constexpr double two_pi = 2.0 * 3.14159265358979323846;
  const double f0 = start_frequency_Hz, f1 = end_frequency_Hz, T = duration_s;
  // The phase at min(t, T) and its derivatives there, then continued at f1 beyond T.
  const double ts = std::fmin(std::fmax(t, 0.0), T);
  double p0 = 0.0, p1 = 0.0, p2 = 0.0, p3 = 0.0;
  if (logarithmic && f1 != f0) {
    const double rate = std::log(f1 / f0) / T;  // f(t) = f0 exp(rate t)
    const double f = f0 * std::exp(rate * ts);
    p0 = two_pi * (f - f0) / rate;
    p1 = two_pi * f;
    p2 = p1 * rate;
    p3 = p2 * rate;
  } else {
    const double k = (f1 - f0) / T;  // f(t) = f0 + k t
    p0 = two_pi * (f0 * ts + 0.5 * k * ts * ts);
    p1 = two_pi * (f0 + k * ts);
    p2 = two_pi * k;
  }
  if (t > T) {
    p0 += two_pi * f1 * (t - T);
    p2 = 0.0;
    p3 = 0.0;
  }
  return sine_of_phase(amplitude_m, offset_m, p0, p1, p2, p3);
}

ReferenceSample MultisineTrajectory::evaluate(double t) const noexcept {
  constexpr double two_pi = 2.0 * 3.14159265358979323846;
  ReferenceSample r{offset_m, 0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < amplitudes_m.size(); ++i) {
    const double w = two_pi * frequencies_Hz[i];
    const ReferenceSample c =
        sine_of_phase(amplitudes_m[i], 0.0, w * t + phases_rad[i], w, 0.0, 0.0);
    r.x_m += c.x_m;
    r.v_m_per_s += c.v_m_per_s;
    r.a_m_per_s2 += c.a_m_per_s2;
    r.j_m_per_s3 += c.j_m_per_s3;
  }
  return r;
}

}  // namespace hyservo

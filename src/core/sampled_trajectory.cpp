// SampledTrajectory (trajectory.hpp): degree-7 Hermite interpolation between samples.
#include <cmath>
#include <stdexcept>
#include <string>

#include "hyservo/core/trajectory.hpp"

namespace hyservo {
namespace {

// p(τ) = Σ c_i τ^i on τ ∈ [0, 1] with p, p', p'', p''' at τ = 0 and 1 those of samples a and b
// in τ (time derivatives times h^n). c0 … c3 come from a; c4 … c7 solve the four conditions at
// τ = 1, whose matrix [[1 1 1 1] [4 5 6 7] [12 20 30 42] [24 60 120 210]] has the inverse below.
std::array<double, 8> hermite7(const ReferenceSample& a, const ReferenceSample& b, double h) {
  const double h2 = h * h, h3 = h2 * h;
  const double c0 = a.x_m, c1 = a.v_m_per_s * h, c2 = 0.5 * a.a_m_per_s2 * h2,
               c3 = a.j_m_per_s3 * h3 / 6.0;
  const double r0 = b.x_m - (c0 + c1 + c2 + c3);
  const double r1 = b.v_m_per_s * h - (c1 + 2.0 * c2 + 3.0 * c3);
  const double r2 = b.a_m_per_s2 * h2 - (2.0 * c2 + 6.0 * c3);
  const double r3 = b.j_m_per_s3 * h3 - 6.0 * c3;
  return {c0,
          c1,
          c2,
          c3,
          35.0 * r0 - 15.0 * r1 + 2.5 * r2 - r3 / 6.0,
          -84.0 * r0 + 39.0 * r1 - 7.0 * r2 + 0.5 * r3,
          70.0 * r0 - 34.0 * r1 + 6.5 * r2 - 0.5 * r3,
          -20.0 * r0 + 10.0 * r1 - 2.0 * r2 + r3 / 6.0};
}

bool finite(const ReferenceSample& r) {
  return std::isfinite(r.x_m) && std::isfinite(r.v_m_per_s) && std::isfinite(r.a_m_per_s2) &&
         std::isfinite(r.j_m_per_s3);
}

}  // namespace

SampledTrajectory::SampledTrajectory(double step_s, std::vector<ReferenceSample> samples)
    : step_s_(step_s) {
  if (!(step_s > 0.0 && std::isfinite(step_s))) {
    throw std::invalid_argument("sampled trajectory: the sample step must be > 0 and finite");
  }
  if (samples.size() < 2) {
    throw std::invalid_argument("sampled trajectory: at least two samples are needed");
  }
  std::vector<std::array<double, 8>> c(samples.size() - 1);
  for (std::size_t i = 0; i + 1 < samples.size(); ++i) {
    if (!finite(samples[i]) || !finite(samples[i + 1])) {
      throw std::invalid_argument("sampled trajectory: sample " + std::to_string(i) +
                                  " or the next is not finite");
    }
    c[i] = hermite7(samples[i], samples[i + 1], step_s);
  }
  samples_ = std::make_shared<const std::vector<ReferenceSample>>(std::move(samples));
  coefficients_ = std::make_shared<const std::vector<std::array<double, 8>>>(std::move(c));
}

ReferenceSample SampledTrajectory::evaluate(double t) const noexcept {
  const std::vector<ReferenceSample>& s = *samples_;
  if (!(t > 0.0)) return s.front();
  const double position = t / step_s_;
  const auto last = static_cast<double>(s.size() - 1);
  // The last sample as given (within rounding of t = k T_s), then at rest.
  if (!(position <= last + 1e-9)) return {s.back().x_m, 0.0, 0.0, 0.0};
  if (position >= last) return s.back();
  const auto i = static_cast<std::size_t>(position);
  const double tau = position - static_cast<double>(i);
  const std::array<double, 8>& c = (*coefficients_)[i];
  // p and its τ-derivatives by Horner, then back to time (1/h per derivative).
  double p0 = c[7], p1 = 7.0 * c[7], p2 = 42.0 * c[7], p3 = 210.0 * c[7];
  for (int n = 6; n >= 0; --n) {
    p0 = p0 * tau + c[n];
    if (n >= 1) p1 = p1 * tau + n * c[n];
    if (n >= 2) p2 = p2 * tau + n * (n - 1) * c[n];
    if (n >= 3) p3 = p3 * tau + n * (n - 1) * (n - 2) * c[n];
  }
  const double inv_h = 1.0 / step_s_;
  return {p0, p1 * inv_h, p2 * inv_h * inv_h, p3 * inv_h * inv_h * inv_h};
}

}  // namespace hyservo

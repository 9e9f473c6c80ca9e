#include "hyservo/controller.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hyservo {
namespace {

void require_positive(const char* controller, const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string(controller) + " gain " + name + " = " +
                                std::to_string(value) + " is out of range: expected > 0");
  }
}

void require_period(double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("controller period_s = " + std::to_string(period_s) +
                                " is out of range: expected > 0");
  }
}

constexpr double sign(double x) noexcept {
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

// Projection of a tanh coordinate onto [−1, 1]; returns true when it was active.
bool project_unit(double& x) noexcept {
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

// ż2 + k2 z2 from the measured states and the reference (z3 without SRISE's filter term; RISE's
// z3), shared by SRISE and RISE.
double unfiltered_z3(double k1, double k2, const Measurement& y,
                     const ReferenceSample& r) noexcept {
  const double z1 = y.x1_m - r.x_m;
  const double dz1 = y.x2_m_per_s - r.v_m_per_s;
  const double ddz1 = y.x3_m_per_s2 - r.a_m_per_s2;
  const double z2 = dz1 + k1 * z1;
  const double dz2 = ddz1 + k1 * dz1;
  return dz2 + k2 * z2;
}

constexpr std::array<const char*, 2> kSriseInternals{"tanh_zf", "tanh_v"};
constexpr std::array<const char*, 1> kRiseInternals{"rise_integral_V"};
constexpr std::array<const char*, 1> kPidInternals{"pid_integral_V"};

}  // namespace

double feedforward_V(const Theta& n, const ReferenceSample& r) noexcept {
  return n.theta1 * r.j_m_per_s3 + n.theta2 * r.v_m_per_s + n.theta3 * r.a_m_per_s2;
}

void SriseGains::validate() const {
  require_positive("srise", "k1", k1);
  require_positive("srise", "k2", k2);
  require_positive("srise", "k3", k3);
  require_positive("srise", "kr1", kr1);
  require_positive("srise", "kr2", kr2);
  require_positive("srise", "beta", beta);
  require_positive("srise", "gamma1", gamma1);
}

SriseController::SriseController(const Theta& nominal, const SriseGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  require_period(period_s);
}

void SriseController::reset() noexcept {
  q_ = w_ = q_out_ = w_out_ = z3_ = 0.0;
  projected_steps_ = 0;
}

double SriseController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const SriseGains& g = gains_;
  const double z3 = unfiltered_z3(g.k1, g.k2, y, r) + q_;
  const double u = feedforward_V(nominal_, r) + g.gamma1 * w_;
  q_out_ = q_;
  w_out_ = w_;
  z3_ = z3;
  q_ += period_s_ * (-g.gamma1 * g.kr1 * z3 - g.kr2 * q_);
  w_ += period_s_ * (-g.kr1 * g.k3 * z3 - g.beta * sign(z3));
  const bool projected_q = project_unit(q_);
  const bool projected_w = project_unit(w_);
  if (projected_q || projected_w) ++projected_steps_;
  return u;
}

std::span<const char* const> SriseController::internal_names() const noexcept {
  return kSriseInternals;
}

double SriseController::internal(std::size_t i) const noexcept {
  return i == 0 ? q_out_ : w_out_;
}

void RiseGains::validate() const {
  require_positive("rise", "k1", k1);
  require_positive("rise", "k2", k2);
  require_positive("rise", "k3", k3);
  require_positive("rise", "kr1", kr1);
  require_positive("rise", "beta", beta);
}

RiseController::RiseController(const Theta& nominal, const RiseGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  require_period(period_s);
}

void RiseController::reset() noexcept {
  integral_ = integral_out_ = z3_initial_ = 0.0;
  first_ = true;
}

double RiseController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const RiseGains& g = gains_;
  const double z3 = unfiltered_z3(g.k1, g.k2, y, r);
  if (first_) {
    z3_initial_ = z3;
    first_ = false;
  }
  const double u = feedforward_V(nominal_, r) - g.kr1 * (z3 - z3_initial_) - integral_;
  integral_out_ = integral_;
  integral_ += period_s_ * (g.kr1 * g.k3 * z3 + g.beta * sign(z3));
  return u;
}

std::span<const char* const> RiseController::internal_names() const noexcept {
  return kRiseInternals;
}

double RiseController::internal(std::size_t /*i*/) const noexcept {
  return integral_out_;
}

void PidGains::validate() const {
  require_positive("pid", "kp", kp);
  auto non_negative = [](const char* name, double v) {
    if (!(std::isfinite(v) && v >= 0.0)) {
      throw std::invalid_argument(std::string("pid gain ") + name + " = " + std::to_string(v) +
                                  " is out of range: expected >= 0");
    }
  };
  non_negative("ki", ki);
  non_negative("kd", kd);
  if (ki > 0.0) require_positive("pid", "tracking_time_s", tracking_time_s);
  require_positive("pid", "u_limit_V", u_limit_V);
}

PidController::PidController(const Theta& nominal, const PidGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  require_period(period_s);
}

void PidController::reset() noexcept {
  integral_ = integral_out_ = 0.0;
}

double PidController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const PidGains& g = gains_;
  const double e = r.x_m - y.x1_m;
  const double de = r.v_m_per_s - y.x2_m_per_s;
  const double u = nominal_.theta2 * r.v_m_per_s + g.kp * e + integral_ + g.kd * de;
  integral_out_ = integral_;
  if (g.ki > 0.0) {
    const double applied = std::clamp(u, -g.u_limit_V, g.u_limit_V);
    integral_ += period_s_ * (g.ki * e + (applied - u) / g.tracking_time_s);
  }
  return u;
}

std::span<const char* const> PidController::internal_names() const noexcept {
  return kPidInternals;
}

double PidController::internal(std::size_t /*i*/) const noexcept {
  return integral_out_;
}

}  // namespace hyservo

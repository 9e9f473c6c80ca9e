#include "hyservo/adrc.hpp"

#include <array>
#include <cmath>

#include "controller_util.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 2> kAdrcInternals{"adrc_x3_hat_m_per_s2", "adrc_disturbance_V"};
}  // namespace

void AdrcGains::validate() const {
  validate_fields("adrc gain", *this, kAdrcGainFields);
}

namespace {

// P(n, x) = 1 − e^{−x} Σ_{m<n} x^m/m!, the regularised lower incomplete gamma function of
// integer order: by its series e^{−x} Σ_{m≥n} x^m/m! for x ≤ 1 (no cancellation), else
// directly.
double lower_gamma_regularised(int n, double x) noexcept {
  double term = 1.0;  // x^m / m!
  double head = 0.0;  // Σ_{m<n}
  for (int m = 0; m < n; ++m) {
    head += term;
    term *= x / (m + 1);
  }
  if (x > 1.0) return 1.0 - std::exp(-x) * head;
  double tail = 0.0;  // Σ_{m≥n}; term is x^n/n! here
  for (int m = n; m < n + 40 && term > 1e-18 * tail; ++m) {
    tail += term;
    term *= x / (m + 1);
  }
  return std::exp(-x) * tail;
}

}  // namespace

ExtendedStateObserver::ExtendedStateObserver(double omega_o_rad_per_s, double period_s) noexcept
    : l1_(2.0 * omega_o_rad_per_s), l2_(omega_o_rad_per_s * omega_o_rad_per_s) {
  const double w = omega_o_rad_per_s;
  const double T = period_s;
  const double x = w * T;
  const double n[2][2] = {{-w, 1.0}, {-w * w, w}};  // N = A + ω_o I, N² = 0
  const double g1 = lower_gamma_regularised(1, x) / w;
  const double g2 = lower_gamma_regularised(2, x) / (w * w);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const double identity = i == j ? 1.0 : 0.0;
      phi_[i][j] = std::exp(-x) * (identity + n[i][j] * T);
      g_[i][j] = g1 * identity + g2 * n[i][j];
    }
  }
}

void ExtendedStateObserver::reset(double x3_m_per_s2) noexcept {
  z3_ = x3_m_per_s2;
  zf_ = 0.0;
}

void ExtendedStateObserver::advance(double v_m_per_s3, double x3_m_per_s2) noexcept {
  const double b0 = v_m_per_s3 + l1_ * x3_m_per_s2;  // B v + L x3
  const double b1 = l2_ * x3_m_per_s2;
  const double z3 = phi_[0][0] * z3_ + phi_[0][1] * zf_ + g_[0][0] * b0 + g_[0][1] * b1;
  const double zf = phi_[1][0] * z3_ + phi_[1][1] * zf_ + g_[1][0] * b0 + g_[1][1] * b1;
  z3_ = z3;
  zf_ = zf;
}

AdrcController::AdrcController(const Theta& nominal, const AdrcGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), observer_(gains.omega_o_rad_per_s, period_s) {
  gains_.validate();
  detail::require_period(period_s);
  if (!(nominal.theta1 > 0.0)) {
    throw std::invalid_argument("adrc: theta1n = " + format_number(nominal.theta1) +
                                " is out of range: expected > 0 (b0 = 1/theta1n)");
  }
}

void AdrcController::reset() noexcept {
  observer_.reset(0.0);
  x2_previous_ = x3_previous_ = 0.0;
  first_ = true;
}

double AdrcController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const Theta& n = nominal_;
  if (first_) {
    observer_.reset(y.x3_m_per_s2);
    first_ = false;
  } else {
    const double known =
        (y.u_applied_V - n.theta2 * x2_previous_ - n.theta3 * x3_previous_) / n.theta1;
    observer_.advance(known, x3_previous_);
  }
  x2_previous_ = y.x2_m_per_s;
  x3_previous_ = y.x3_m_per_s2;
  const double w = gains_.omega_c_rad_per_s;
  const double e1 = y.x1_m - r.x_m;
  const double e2 = y.x2_m_per_s - r.v_m_per_s;
  const double e3 = y.x3_m_per_s2 - r.a_m_per_s2;
  const double u0 = r.j_m_per_s3 - 3.0 * w * e3 - 3.0 * w * w * e2 - w * w * w * e1;
  return n.theta1 * (u0 - observer_.f_hat()) + n.theta2 * y.x2_m_per_s + n.theta3 * y.x3_m_per_s2;
}

std::span<const char* const> AdrcController::internal_names() const noexcept {
  return kAdrcInternals;
}

double AdrcController::internal(std::size_t i) const noexcept {
  return i == 0 ? observer_.x3_hat() : nominal_.theta1 * observer_.f_hat();
}

std::unique_ptr<ControllerLanes> AdrcController::lanes(std::span<Controller* const> group) const {
  return lanes_of<AdrcController>(group);
}

namespace {

ControllerSpec adrc_spec() {
  ControllerSpec spec;
  spec.name = std::string("adrc");
  spec.label = std::string("ADRC");
  spec.description = std::string(
      "linear ADRC: model-assisted extended state observer of the total disturbance, "
      "bandwidth-parameterised (Gao), fed the applied input");
  spec.fields = field_infos(kAdrcGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<AdrcController>(
        c.nominal, from_field_values<AdrcGains>(v, kAdrcGainFields), c.period_s);
  };
  spec.order = 50;
  spec.color = std::string("#56B4E9");  // Okabe-Ito sky blue
  spec.line_style = std::string("-..");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(adrc_spec);

}  // namespace hyservo

#include "hyservo/control/adrc.hpp"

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

ExtendedStateObserver::ExtendedStateObserver(double omega_o_rad_per_s, double period_s) noexcept {
  const double w = omega_o_rad_per_s;
  const double T = period_s;
  const double x = w * T;
  const double n[2][2] = {{-w, 1.0}, {-w * w, w}};  // N = A + ω_o I, N² = 0
  const double g1 = lower_gamma_regularised(1, x) / w;
  const double g2 = lower_gamma_regularised(2, x) / (w * w);
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double identity = i == j ? 1.0 : 0.0;
      map_.phi[2 * i + j] = std::exp(-x) * (identity + n[i][j] * T);
      map_.g[2 * i + j] = g1 * identity + g2 * n[i][j];
    }
  }
  map_.l1 = 2.0 * w;
  map_.l2 = w * w;
}

void ExtendedStateObserver::reset(double x3_m_per_s2) noexcept {
  z3_ = x3_m_per_s2;
  zf_ = 0.0;
}

void ExtendedStateObserver::advance(double v_m_per_s3, double x3_m_per_s2) noexcept {
  eso_advance(map_.phi, map_.g, map_.l1, map_.l2, z3_, zf_, v_m_per_s3, x3_m_per_s2);
}

namespace {
AdrcLaw<double>::Params adrc_params(const Theta& n, const AdrcGains& g, double period_s) {
  g.validate();
  detail::require_period(period_s);
  if (!(n.theta1 > 0.0)) {
    throw std::invalid_argument("adrc: theta1n = " + format_number(n.theta1) +
                                " is out of range: expected > 0 (b0 = 1/theta1n)");
  }
  const EsoMap m = ExtendedStateObserver(g.omega_o_rad_per_s, period_s).map();
  return {n.theta1, n.theta2, n.theta3, g.omega_c_rad_per_s, m.phi, m.g, m.l1, m.l2};
}
constexpr AdrcLaw<double>::State kAdrcInitial{0.0, 0.0, 0.0, 0.0, 1.0};
}  // namespace

AdrcController::AdrcController(const Theta& nominal, const AdrcGains& gains, double period_s)
    : LawController(adrc_params(nominal, gains, period_s), kAdrcInitial) {}

std::span<const char* const> AdrcController::internal_names() const noexcept {
  return kAdrcInternals;
}

double AdrcController::internal(std::size_t i) const noexcept {
  return i == 0 ? x3_hat() : params().theta1 * f_hat();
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

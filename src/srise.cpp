#include "hyservo/srise.hpp"

#include <array>
#include <nlohmann/json.hpp>
#include <vector>

#include "controller_util.hpp"
#include "hyservo/bound.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario.hpp"
#include "hyservo/theory.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 2> kSriseInternals{"tanh_zf", "tanh_v"};
}  // namespace

void SriseGains::validate() const {
  validate_fields("srise gain", *this, kSriseGainFields);
}

SriseController::SriseController(const Theta& nominal, const SriseGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  detail::require_period(period_s);
}

void SriseController::reset() noexcept {
  q_ = w_ = q_out_ = w_out_ = z3_ = 0.0;
  projected_steps_ = 0;
}

double SriseController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const SriseGains& g = gains_;
  const double z3 = detail::unfiltered_z3(g.k1, g.k2, y, r) + q_;
  const double u = feedforward_V(nominal_, r) + g.gamma1 * w_;
  q_out_ = q_;
  w_out_ = w_;
  z3_ = z3;
  q_ += period_s_ * (-g.gamma1 * g.kr1 * z3 - g.kr2 * q_);
  w_ += period_s_ * (-g.kr1 * g.k3 * z3 - detail::times_sign(g.beta, z3));
  const bool projected_q = detail::project_unit(q_);
  const bool projected_w = detail::project_unit(w_);
  if (projected_q || projected_w) ++projected_steps_;
  return u;
}

std::span<const char* const> SriseController::internal_names() const noexcept {
  return kSriseInternals;
}

double SriseController::internal(std::size_t i) const noexcept {
  return i == 0 ? q_out_ : w_out_;
}

namespace detail {

// SRISE's step() on two lanes (PairLanes): the products of gains step() forms first, (−γ1) kr1
// and (−kr1) k3, formed once per pair.
struct SriseLaneLaw {
  struct Coefficients {
    Pair k1, k2, gamma1, q_gain /* (−γ1) kr1 */, kr2, w_gain /* (−kr1) k3 */, beta, period;
    Pair theta1, theta2, theta3;
  };
  static Coefficients coefficients(const SriseController& a, const SriseController& b) {
    const SriseGains& x = a.gains_;
    const SriseGains& y = b.gains_;
    return {Pair{x.k1, y.k1},
            Pair{x.k2, y.k2},
            Pair{x.gamma1, y.gamma1},
            Pair{-x.gamma1 * x.kr1, -y.gamma1 * y.kr1},
            Pair{x.kr2, y.kr2},
            Pair{-x.kr1 * x.k3, -y.kr1 * y.k3},
            Pair{x.beta, y.beta},
            Pair{a.period_s_, b.period_s_},
            Pair{a.nominal_.theta1, b.nominal_.theta1},
            Pair{a.nominal_.theta2, b.nominal_.theta2},
            Pair{a.nominal_.theta3, b.nominal_.theta3}};
  }
  [[gnu::always_inline]] static Pair step(const Coefficients& c, SriseController& a,
                                          SriseController& b, const Measurement& ya,
                                          const Measurement& yb,
                                          const ReferenceSample& r) noexcept {
    const Pair q = {a.q_, b.q_};
    const Pair w = {a.w_, b.w_};
    const Pair z3 = unfiltered_z3(c.k1, c.k2, ya, yb, r) + q;
    const Pair u = feedforward_V(c.theta1, c.theta2, c.theta3, r) + c.gamma1 * w;
    Pair q_next = q + c.period * (c.q_gain * z3 - c.kr2 * q);
    Pair w_next = w + c.period * (c.w_gain * z3 - times_sign(c.beta, z3));
    const auto projected_q = project_unit(q_next);
    const auto projected_w = project_unit(w_next);
    const auto projected = projected_q | projected_w;  // −1 where either was projected
    a.q_out_ = q[0];
    b.q_out_ = q[1];
    a.w_out_ = w[0];
    b.w_out_ = w[1];
    a.z3_ = z3[0];
    b.z3_ = z3[1];
    a.q_ = q_next[0];
    b.q_ = q_next[1];
    a.w_ = w_next[0];
    b.w_ = w_next[1];
    a.projected_steps_ -= projected[0];
    b.projected_steps_ -= projected[1];
    return u;
  }
};

}  // namespace detail

std::unique_ptr<ControllerLanes> SriseController::lanes(std::span<Controller* const> group) const {
  return detail::pair_lanes<SriseController, detail::SriseLaneLaw>(group);
}

std::optional<SriseGains> srise_gains(const Scenario& s) {
  return gains_of<SriseGains>(s, "srise", kSriseGainFields);
}

namespace {

ControllerSpec srise_spec() {
  ControllerSpec spec;
  spec.name = std::string("srise");
  spec.label = std::string("SRISE");
  spec.description =
      "saturated RISE of the paper, (9) and (12): |u - u_a| <= gamma1 by construction";
  spec.fields = field_infos(kSriseGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<SriseController>(
        c.nominal, from_field_values<SriseGains>(v, kSriseGainFields), c.period_s);
  };
  spec.check = [](const ControllerContext& c, GainValues v) -> std::optional<FieldProblem> {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    if (g.gamma1 > c.u_sat_V) {
      return FieldProblem{6, "expected <= simulation.u_sat_V = " + format_number(c.u_sat_V) +
                                 " V (|u_s| <= gamma1 is the bound (13))"};
    }
    return std::nullopt;
  };
  spec.design_margin = [](const ControllerContext& c, GainValues v) -> std::optional<double> {
    return lambda_20(c.nominal, from_field_values<SriseGains>(v, kSriseGainFields)).lambda_min;
  };
  spec.design_margin_name = std::string("lambda_min of Lambda (20)");
  spec.command_bound = [](const ControllerContext& c, GainValues v) -> std::optional<double> {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    return feedforward_bound(c.nominal, *c.trajectory, c.horizon_s, c.period_s, g.gamma1).u_bar_V;
  };
  spec.summary = [](const ControllerContext& c, GainValues v) {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    const FeedforwardBound b =
        feedforward_bound(c.nominal, *c.trajectory, c.horizon_s, c.period_s, g.gamma1);
    return nlohmann::json{{"bound13",
                           {{"u_bar_V", b.u_bar_V},
                            {"sum_of_suprema_V", b.sum_of_suprema_V},
                            {"max_abs_feedforward_V", b.max_abs_feedforward_V},
                            {"holds", b.u_bar_V <= c.u_sat_V}}}};
  };
  spec.order = 10;
  spec.color = std::string("#0072B2");  // Okabe-Ito blue
  spec.line_style = std::string("-");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(srise_spec);

}  // namespace hyservo

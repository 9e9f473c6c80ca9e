#include "hyservo/pid.hpp"

#include <algorithm>
#include <array>
#include <nlohmann/json.hpp>
#include <vector>

#include "controller_util.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 1> kPidInternals{"pid_integral_V"};
}  // namespace

void PidGains::validate() const {
  validate_fields("pid gain", *this, kPidGainFields);
  if (ki > 0.0 && !(tracking_time_s > 0.0)) {
    throw std::invalid_argument("pid gain tracking_time_s = " + format_number(tracking_time_s) +
                                " is out of range: expected > 0 when ki > 0");
  }
  if (!(std::isfinite(u_limit_V) && u_limit_V > 0.0)) {
    throw std::invalid_argument("pid gain u_limit_V = " + format_number(u_limit_V) +
                                " is out of range: expected > 0");
  }
}

PidController::PidController(const Theta& nominal, const PidGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  detail::require_period(period_s);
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

namespace detail {

// PID's step() on two lanes (PairLanes); a lane with ki = 0 keeps its integral (the update is
// computed and not taken, where step() skips it).
struct PidLaneLaw {
  struct Coefficients {
    Pair kp, ki, kd, u_limit, tracking_time, period, theta2;
  };
  static Coefficients coefficients(const PidController& a, const PidController& b) {
    const PidGains& x = a.gains_;
    const PidGains& y = b.gains_;
    return {Pair{x.kp, y.kp},
            Pair{x.ki, y.ki},
            Pair{x.kd, y.kd},
            Pair{x.u_limit_V, y.u_limit_V},
            Pair{x.tracking_time_s, y.tracking_time_s},
            Pair{a.period_s_, b.period_s_},
            Pair{a.nominal_.theta2, b.nominal_.theta2}};
  }
  [[gnu::always_inline]] static Pair step(const Coefficients& c, PidController& a, PidController& b,
                                          const Measurement& ya, const Measurement& yb,
                                          const ReferenceSample& r) noexcept {
    const Pair zero = {0.0, 0.0};
    const Pair integral = {a.integral_, b.integral_};
    const Pair e = r.x_m - Pair{ya.x1_m, yb.x1_m};
    const Pair de = r.v_m_per_s - Pair{ya.x2_m_per_s, yb.x2_m_per_s};
    const Pair u = c.theta2 * r.v_m_per_s + c.kp * e + integral + c.kd * de;
    // std::clamp(u, −u_limit, u_limit): the lower bound where u is below it, else the upper
    // where u is above it, else u.
    const Pair low = -c.u_limit;
    const Pair applied = select(u < low, low, select(c.u_limit < u, c.u_limit, u));
    const Pair updated = integral + c.period * (c.ki * e + (applied - u) / c.tracking_time);
    const Pair next = select(c.ki > zero, updated, integral);
    a.integral_out_ = integral[0];
    b.integral_out_ = integral[1];
    a.integral_ = next[0];
    b.integral_ = next[1];
    return u;
  }
};

}  // namespace detail

std::unique_ptr<ControllerLanes> PidController::lanes(std::span<Controller* const> group) const {
  return detail::pair_lanes<PidController, detail::PidLaneLaw>(group);
}

namespace {

PidGains pid_gains(const ControllerContext& c, GainValues v) {
  PidGains base;
  base.u_limit_V = c.u_sat_V;
  return from_field_values<PidGains>(v, kPidGainFields, base);
}

ControllerSpec pid_spec() {
  ControllerSpec spec;
  spec.name = std::string("pid");
  spec.label = std::string("PID");
  spec.description =
      "PID with velocity feedforward and back-calculation anti-windup (industrial baseline)";
  spec.fields = field_infos(kPidGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<PidController>(c.nominal, pid_gains(c, v), c.period_s);
  };
  spec.check = [](const ControllerContext& c, GainValues v) -> std::optional<FieldProblem> {
    const PidGains g = pid_gains(c, v);
    if (g.ki > 0.0 && !(g.tracking_time_s > 0.0)) {
      return FieldProblem{2, "expected > 0 s when ki > 0 (the anti-windup's time constant)"};
    }
    return std::nullopt;
  };
  spec.summary = [](const ControllerContext& c, GainValues) {
    return nlohmann::json{{"gains", {{"u_limit_V", c.u_sat_V}}}};  // the limit it tracks
  };
  spec.order = 30;
  spec.color = std::string("#009E73");  // Okabe-Ito bluish green
  spec.line_style = std::string("-.");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(pid_spec);

}  // namespace hyservo

// A controller of your own as a hyservo plugin: one file, built against the installed package
// (see CMakeLists.txt beside it), loaded with `hyservo <command> ... --plugin libexample_pd.so`.
//
//   u = θ2n ẋ1d + kp (x1d − x1) + kd (ẋ1d − x2)
//
// a PD position law with the design model's velocity feedforward: θ2n ẋ1d is the command that
// holds the velocity ẋ1d on the design model (5) in steady state.
//
// The law is written once over the number it computes with (hyservo/control/law.hpp): `double` for
// a run's step(), two runs at a time for a Monte Carlo study's lanes, bit for bit the same.
#include <array>
#include <memory>

#include <hyservo/control/law.hpp>
#include <hyservo/registry.hpp>

// A named namespace, not an anonymous one: the law is a template argument of hyservo's lanes.
namespace example_pd {

template <class T>
struct ExamplePdLaw {
  struct Params {
    T theta2, kp, kd;
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.theta2...), f(s.kp...), f(s.kd...));
    }
  };
  struct State {
    T error;  // x1d − x1 of the last step
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      f(s.error...);
    }
  };
  static T step(const Params& p, State& s, const hyservo::MeasurementOf<T>& y,
                const hyservo::ReferenceSample& r) noexcept {
    s.error = r.x_m - y.x1_m;
    return p.theta2 * r.v_m_per_s + p.kp * s.error + p.kd * (r.v_m_per_s - y.x2_m_per_s);
  }
};

class ExamplePd final : public hyservo::LawController<ExamplePdLaw> {
 public:
  ExamplePd(const hyservo::Theta& nominal, double kp, double kd)
      : LawController({nominal.theta2, kp, kd}, {}) {}
  const char* name() const noexcept override { return "example_pd"; }
  std::span<const char* const> internal_names() const noexcept override { return kInternals; }
  double internal(std::size_t) const noexcept override { return state().error; }

 private:
  static constexpr std::array<const char*, 1> kInternals{"example_pd_error_m"};
};

}  // namespace example_pd

namespace {

hyservo::ControllerSpec example_pd_spec() {
  using hyservo::Range;
  using hyservo::TuneScale;
  hyservo::ControllerSpec spec;
  spec.name = std::string("example_pd");
  spec.label = std::string("example PD");
  spec.description = std::string("PD with velocity feedforward (the plugin example)");
  spec.fields = {
      {"kp", "V/m", Range::positive(), 150.0, "proportional gain on x1d - x1", TuneScale::log},
      {"kd", "V*s/m", Range::non_negative(), 0.0, "gain on the velocity error x1d' - x2",
       TuneScale::log}};
  spec.make = [](const hyservo::ControllerContext& c,
                 hyservo::GainValues v) -> std::unique_ptr<hyservo::Controller> {
    return std::make_unique<example_pd::ExamplePd>(c.nominal, v[0], v[1]);
  };
  spec.color = std::string("#2ca02c");
  spec.line_style = std::string("-.");
  return spec;
}

}  // namespace

HYSERVO_PLUGIN(registry) {
  registry.add_controller(example_pd_spec());
}

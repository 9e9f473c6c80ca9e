// A controller of your own as a hyservo plugin: one file, built against the installed package
// (see CMakeLists.txt beside it), loaded with `hyservo <command> ... --plugin libexample_pd.so`.
//
//   u = θ2n ẋ1d + kp (x1d − x1) + kd (ẋ1d − x2)
//
// a PD position law with the design model's velocity feedforward: θ2n ẋ1d is the command that
// holds the velocity ẋ1d on the design model (5) in steady state.
#include <array>
#include <memory>

#include <hyservo/registry.hpp>

namespace {

class ExamplePd final : public hyservo::Controller {
 public:
  ExamplePd(const hyservo::Theta& nominal, double kp, double kd)
      : nominal_(nominal), kp_(kp), kd_(kd) {}
  const char* name() const noexcept override { return "example_pd"; }
  void reset() noexcept override { error_ = 0.0; }
  double step(const hyservo::Measurement& y, const hyservo::ReferenceSample& r) noexcept override {
    error_ = r.x_m - y.x1_m;
    return nominal_.theta2 * r.v_m_per_s + kp_ * error_ + kd_ * (r.v_m_per_s - y.x2_m_per_s);
  }
  std::span<const char* const> internal_names() const noexcept override { return kInternals; }
  double internal(std::size_t) const noexcept override { return error_; }
  // Optional: a Monte Carlo study steps its samples' ExamplePd together, step() inlined (the
  // same results as without it, faster).
  std::unique_ptr<hyservo::ControllerLanes> lanes(
      std::span<hyservo::Controller* const> group) const override {
    return hyservo::lanes_of<ExamplePd>(group);
  }

 private:
  static constexpr std::array<const char*, 1> kInternals{"example_pd_error_m"};
  hyservo::Theta nominal_;
  double kp_, kd_;
  double error_ = 0.0;
};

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
    return std::make_unique<ExamplePd>(c.nominal, v[0], v[1]);
  };
  spec.color = std::string("#2ca02c");
  spec.line_style = std::string("-.");
  return spec;
}

}  // namespace

HYSERVO_PLUGIN(registry) {
  registry.add_controller(example_pd_spec());
}

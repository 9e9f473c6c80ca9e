#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "hyservo/core/disturbance.hpp"

using namespace hyservo;

TEST(WindowSine, PaperFigure4Reading) {
  const WindowSineDisturbance d{};  // 1000 N, ω = π, [10, 12] s
  EXPECT_EQ(d.evaluate(9.999).f_N, 0.0);
  EXPECT_EQ(d.evaluate(12.001).f_N, 0.0);
  EXPECT_NEAR(d.evaluate(10.5).f_N, 1000.0, 1e-9);
  EXPECT_NEAR(d.evaluate(11.5).f_N, -1000.0, 1e-9);
  EXPECT_NEAR(d.evaluate(10.0).f_N, 0.0, 1e-12);
  EXPECT_NEAR(d.evaluate(12.0).f_N, 0.0, 1e-9);  // continuous at both ends
  EXPECT_NEAR(d.evaluate(10.0).df_N_per_s, 1000.0 * M_PI, 1e-9);
  const double h = 1e-6;
  EXPECT_NEAR(d.evaluate(10.7).df_N_per_s,
              (d.evaluate(10.7 + h).f_N - d.evaluate(10.7 - h).f_N) / (2 * h), 1e-3);
}

TEST(Disturbance, SumOfComponentsAndWindow) {
  const Disturbance none;
  EXPECT_EQ(none.evaluate(11.0).f_N, 0.0);
  EXPECT_FALSE(none.window().has_value());
  const Disturbance d({WindowSineDisturbance{}, ConstantDisturbance{50.0, 1.0},
                       WindowSineDisturbance{10.0, M_PI, 14.0, 15.0}});
  EXPECT_EQ(d.evaluate(0.5).f_N, 0.0);
  EXPECT_NEAR(d.evaluate(10.5).f_N, 1050.0, 1e-9);
  EXPECT_NEAR(d.evaluate(14.5).f_N, 60.0, 1e-9);
  ASSERT_TRUE(d.window().has_value());
  EXPECT_EQ(d.window()->first, 10.0);
  EXPECT_EQ(d.window()->second, 15.0);
}

TEST(Disturbance, TheForceAloneIsTheSampleForceBitwise) {
  // force_N (one sine) is what the simulator evaluates at every stage time; evaluate().f_N (a
  // sine beside a cosine, which the compiler may fuse into sincos) what the pinned results were
  // made with. Over a million stage times of drawn windows and a step.
  std::uint64_t state = 12345;
  auto uniform = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  long differing = 0;
  for (int w = 0; w < 100; ++w) {
    WindowSineDisturbance s;
    s.amplitude_N = 500.0 + 1000.0 * uniform();
    s.angular_frequency_rad_per_s = 3.14159265358979323846 * (0.5 + uniform());
    s.start_s = 1.0 + 18.0 * uniform();
    s.end_s = s.start_s + 2.0 / (0.5 + uniform());
    WindowSineDisturbance negative = s;
    negative.amplitude_N = -s.amplitude_N;
    // Two components, and one window sine alone of either sign (a negative amplitude gives −0 at
    // the window's start, which the sum from 0.0 turns into +0).
    for (const Disturbance& d : {Disturbance({s, ConstantDisturbance{-200.0 * uniform(), 15.0}}),
                                 Disturbance({s}), Disturbance({negative})}) {
      const double h = 2e-4 / 4;
      for (int j = 0; j < 10000; ++j) {
        const double t = j == 0 ? s.start_s : s.start_s - 0.01 + 0.5 * h * j + 1e-7 * uniform();
        const double a = d.force_N(t), b = d.evaluate(t).f_N;
        if (std::memcmp(&a, &b, sizeof a) != 0) ++differing;
      }
    }
  }
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(Disturbance{}.force_N(3.0), 0.0);
}

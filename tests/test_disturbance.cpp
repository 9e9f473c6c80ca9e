#include <gtest/gtest.h>

#include <cmath>

#include "hyservo/disturbance.hpp"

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

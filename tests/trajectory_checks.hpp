// Checks shared by the trajectory tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>

#include "hyservo/core/trajectory.hpp"

namespace hyservo::test {

/// Each analytic derivative of `tr` at t against a 4th-order central difference (step h) of the
/// one below it, within tol_rel · (floor + |difference|).
inline void expect_derivatives_match(const Trajectory& tr, double t, double tol_rel, double h,
                                     double floor) {
  auto at = [&](double s) { return evaluate(tr, s); };
  auto cd = [&](auto get) {
    return (-get(at(t + 2 * h)) + 8 * get(at(t + h)) - 8 * get(at(t - h)) + get(at(t - 2 * h))) /
           (12 * h);
  };
  const ReferenceSample r = at(t);
  const double v = cd([](const ReferenceSample& s) { return s.x_m; });
  const double a = cd([](const ReferenceSample& s) { return s.v_m_per_s; });
  const double j = cd([](const ReferenceSample& s) { return s.a_m_per_s2; });
  EXPECT_NEAR(r.v_m_per_s, v, tol_rel * (floor + std::fabs(v))) << "t = " << t;
  EXPECT_NEAR(r.a_m_per_s2, a, tol_rel * (floor + std::fabs(a))) << "t = " << t;
  EXPECT_NEAR(r.j_m_per_s3, j, tol_rel * (floor + std::fabs(j))) << "t = " << t;
}

}  // namespace hyservo::test

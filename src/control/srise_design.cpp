#include "hyservo/control/srise_design.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace hyservo {

LyapunovCoefficients coefficients_15(const Theta& n, const SriseGains& g,
                                     Coefficients which) noexcept {
  const double t1 = n.theta1, t2 = n.theta2, t3 = n.theta3;
  const double k1 = g.k1, k2 = g.k2, k3 = g.k3, kr2 = g.kr2, gk = g.gamma1 * g.kr1;
  LyapunovCoefficients c;
  c.c1 = t1 * (k1 + k2 + k3) - (t1 - 1.0) * gk - t3;
  const double c2_gk = which == Coefficients::derived ? t1 * (k1 + k2 + k3 + kr2) - t3 - k3
                                                      : t1 * (k1 + k2 + k3 + kr2) + t3 + k3;
  c.c2 = c2_gk * gk - t1 * (k1 * k3 + k2 * k3 + k3 * k3 + k1 * k2 + k1 * k1 + k2 * k2) - t2 +
         t3 * (k1 + k2 + k3);
  c.c3 = t1 * (k1 * k2 * k2 + k1 * k1 * k2 + k2 * k2 * k2 + k1 * k1 * k1) + t2 * (k1 + k2) -
         t3 * (k1 * k1 + k1 * k2 + k2 * k2);
  c.c4 = t3 * k1 * k1 * k1 - t1 * k1 * k1 * k1 * k1 - t2 * k1 * k1;
  c.c5 = t1 * (k1 * k2 + k1 * k1 + k2 * k2 + k1 * kr2 + k2 * kr2 + kr2 * kr2) + t2 -
         t3 * (k1 + k2 + kr2);
  return c;
}

LambdaAnalysis lambda_20(const LyapunovCoefficients& c, const SriseGains& g) {
  const double gk = g.gamma1 * g.kr1;
  LambdaAnalysis a;
  auto& m = a.matrix;
  m = {{{g.k1, -0.5, 0.0, 0.0, -c.c4 / 2},
        {-0.5, g.k2, -0.5, 0.5, -c.c3 / 2},
        {0.0, -0.5, g.k3, gk / 2, -(c.c2 + 1.0) / 2},
        {0.0, 0.5, gk / 2, g.kr2, -c.c5 / 2},
        {-c.c4 / 2, -c.c3 / 2, -(c.c2 + 1.0) / 2, -c.c5 / 2, gk - c.c1}}};
  Eigen::Matrix<double, 5, 5> e;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j)
      e(i, j) = m[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> solver(e,
                                                                          Eigen::EigenvaluesOnly);
  for (int i = 0; i < 5; ++i) a.eigenvalues[static_cast<std::size_t>(i)] = solver.eigenvalues()(i);
  a.lambda_min = a.eigenvalues[0];
  a.positive_definite = a.lambda_min > 0.0;
  return a;
}

LambdaAnalysis lambda_20(const Theta& nominal, const SriseGains& g, Coefficients which) {
  return lambda_20(coefficients_15(nominal, g, which), g);
}

LambdaBounds lambda_20_bounds(const Theta& n, double k1, double k2, double k3) noexcept {
  const double t1 = n.theta1, t2 = n.theta2, t3 = n.theta3;
  LambdaBounds out;
  const double c4 = t3 * k1 * k1 * k1 - t1 * k1 * k1 * k1 * k1 - t2 * k1 * k1;
  out.g_lower = c4 * c4 / (4.0 * k1 * t1) + (k1 + k2 + k3) - t3 / t1;
  out.b = t1 * (k1 + k2) - t3;
  out.a = t1 * (k1 * k2 + k1 * k1 + k2 * k2) + t2 - t3 * (k1 + k2);
  out.q = out.b < 0.0 ? 2 : 1;
  out.upper_applies = out.a >= 0.0;
  if (out.upper_applies) {
    const double q2 = static_cast<double>(out.q * out.q);
    out.g_upper = std::max({t3 / t1, std::sqrt(8.0 * k3 * std::max(0.0, -out.b) / t1),
                            std::pow(512.0 * q2 * k3 * k3 * k3 / t1, 0.2)});
  }
  out.no_positive_definite = out.upper_applies && out.g_lower >= out.g_upper;
  return out;
}

GainSearch search_positive_definite_lambda(const Theta& nominal, const SriseGains& base,
                                           const std::vector<double>& gamma1_candidates,
                                           int points_per_decade) {
  GainSearch out;
  out.kr1_min = 1e-8;
  out.kr1_max = 1e14;
  out.kr2_min = 1e-3;
  out.kr2_max = 1e12;
  out.lambda_min = -std::numeric_limits<double>::infinity();
  const int n1 =
      static_cast<int>(std::lround(std::log10(out.kr1_max / out.kr1_min) * points_per_decade));
  const int n2 =
      static_cast<int>(std::lround(std::log10(out.kr2_max / out.kr2_min) * points_per_decade));
  for (int i = 0; i <= n1; ++i) {
    for (int j = 0; j <= n2; ++j) {
      for (double gamma1 : gamma1_candidates) {
        SriseGains g = base;
        g.kr1 = out.kr1_min * std::pow(10.0, static_cast<double>(i) / points_per_decade);
        g.kr2 = out.kr2_min * std::pow(10.0, static_cast<double>(j) / points_per_decade);
        g.gamma1 = gamma1;
        const LambdaAnalysis a = lambda_20(nominal, g);
        ++out.points;
        if (a.lambda_min > out.lambda_min) {
          out.lambda_min = a.lambda_min;
          out.kr1 = g.kr1;
          out.kr2 = g.kr2;
          out.gamma1 = g.gamma1;
        }
      }
    }
  }
  out.found = out.lambda_min > 0.0;
  return out;
}

}  // namespace hyservo

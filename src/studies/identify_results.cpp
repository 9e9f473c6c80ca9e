// The numerical pieces of the identification (identify_detail.hpp) and what it gives a user: the
// physical parameters that θ implies and the identified scenario fragment.
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "identify_detail.hpp"

namespace hyservo {
namespace detail {

Discretised discretise(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, double T) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 2, n + 2);
  M.topLeftCorner(n, n) = A;
  M.block(0, n, n, 1) = B;
  M(n, n + 1) = 1.0 / T;
  const Eigen::MatrixXd E = (M * T).exp();
  return {E.topLeftCorner(n, n), E.block(0, n, n, 1), E.block(0, n + 1, n, 1)};
}

std::vector<double> simulate_design_model(const Theta& theta, const std::array<double, 3>& state,
                                          const MeasuredLog& log) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A(0, 1) = A(1, 2) = 1.0;
  A(2, 1) = -theta.theta2 / theta.theta1;
  A(2, 2) = -theta.theta3 / theta.theta1;
  Eigen::VectorXd B = Eigen::VectorXd::Zero(3);
  B(2) = 1.0 / theta.theta1;
  const Discretised d = discretise(A, B, log.period_s);
  const Eigen::Matrix3d phi = d.phi;
  const Eigen::Vector3d held = d.held;
  Eigen::Vector3d z(state[0], state[1], state[2]);
  std::vector<double> x(log.u_V.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = z(0);
    z = phi * z + held * log.u_V[k];
  }
  return x;
}

ThetaEstimate estimate_of(const Theta& theta, const Eigen::MatrixXd& covariance) {
  ThetaEstimate e;
  e.theta = theta;
  const Eigen::Vector3d se = covariance.diagonal().cwiseSqrt();
  e.standard_error = {se(0), se(1), se(2)};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) e.correlation[i][j] = covariance(i, j) / (se(i) * se(j));
  }
  return e;
}

namespace {

// Σ a_t b_{t−τ} / √(Σa² Σb²) over the rows where both exist, means removed.
double correlation_at(const std::vector<double>& a, const std::vector<double>& b, long lag) {
  const auto n = static_cast<long>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / static_cast<double>(n);
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / static_cast<double>(n);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (long t = 0; t < n; ++t) {
    const double da = a[static_cast<std::size_t>(t)] - ma;
    const double db = b[static_cast<std::size_t>(t)] - mb;
    saa += da * da;
    sbb += db * db;
    if (t - lag >= 0 && t - lag < n) sab += da * (b[static_cast<std::size_t>(t - lag)] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

void analyse_residuals(const MeasuredLog& log, Identification& id) {
  const std::size_t n = log.x1_m.size();
  std::vector<double> e(n);
  const double mean =
      std::accumulate(log.x1_m.begin(), log.x1_m.end(), 0.0) / static_cast<double>(n);
  double ss = 0.0, sd = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    e[k] = log.x1_m[k] - id.simulated_x1_m[k];
    ss += e[k] * e[k];
    sd += (log.x1_m[k] - mean) * (log.x1_m[k] - mean);
  }
  id.residual_rms_m = std::sqrt(ss / static_cast<double>(n));
  id.nrmse_fit_percent = 100.0 * (1.0 - std::sqrt(ss / sd));
  constexpr long kLags = 25;
  id.correlation_band = 2.58 / std::sqrt(static_cast<double>(n));
  id.residuals_white = id.residuals_independent = true;
  for (long lag = 0; lag <= kLags; ++lag) {
    id.residual_autocorrelation.push_back(correlation_at(e, e, lag));
    if (lag > 0 && std::fabs(id.residual_autocorrelation.back()) > id.correlation_band)
      id.residuals_white = false;
  }
  for (long lag = -kLags; lag <= kLags; ++lag) {
    id.residual_input_correlation.push_back(correlation_at(e, log.u_V, lag));
    if (std::fabs(id.residual_input_correlation.back()) > id.correlation_band)
      id.residuals_independent = false;
  }
}

}  // namespace detail

double normal_quantile_two_sided(double level) {
  if (!(level > 0.0 && level < 1.0)) {
    throw std::invalid_argument("normal_quantile_two_sided: level " + format_number(level) +
                                " is not in (0, 1)");
  }
  // erfc(z/√2) = 1 − level, by bisection (erfc decreases).
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > 1.0 - level ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

PlantParameters physical_from_theta(const Theta& theta, const PlantParameters& fixed) {
  PlantParameters p = fixed;
  const double A = fixed.area_m2, kt = fixed.leakage_m5_per_N_s;
  const double c = fixed.total_volume_m3 / (4.0 * fixed.bulk_modulus_Pa);
  const double m_per_kg = theta.theta1 * A / c;                      // m / k_g
  const double b_per_kg = (A * theta.theta3 - kt * m_per_kg) / c;    // B / k_g
  const double one_per_kg = (theta.theta2 - kt * b_per_kg / A) / A;  // 1 / k_g
  p.flow_gain_m3_per_s_V = 1.0 / one_per_kg;
  p.mass_kg = m_per_kg * p.flow_gain_m3_per_s_V;
  p.viscous_friction_N_s_per_m = b_per_kg * p.flow_gain_m3_per_s_V;
  if (!(one_per_kg > 0.0) || !(p.mass_kg > 0.0) || !(p.viscous_friction_N_s_per_m >= 0.0)) {
    throw std::invalid_argument(
        "theta = (" + format_number(theta.theta1) + ", " + format_number(theta.theta2) + ", " +
        format_number(theta.theta3) + ") with area_m2, total_volume_m3, bulk_modulus_Pa and " +
        "leakage_m5_per_N_s of the scenario needs mass_kg = " + format_number(p.mass_kg) +
        ", viscous_friction_N_s_per_m = " + format_number(p.viscous_friction_N_s_per_m) +
        ", flow_gain_m3_per_s_V = " + format_number(p.flow_gain_m3_per_s_V) +
        ": not a physical plant (expected m > 0, B >= 0, k_g > 0); check those four values");
  }
  p.validate();
  return p;
}

}  // namespace hyservo

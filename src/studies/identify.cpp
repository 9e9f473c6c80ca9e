// The design model's θ from a log (identify.hpp): the equation error through a state-variable
// filter, then the output error by Levenberg–Marquardt.
#include "hyservo/studies/identify.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/MatrixFunctions>

#include "identify_detail.hpp"

namespace hyservo {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The filter's start-up left out of the regression: its first kFilterSettlingTimes / λ seconds.
constexpr double kFilterSettlingTimes = 10.0;

// The three regressors of (5) for the filtered signals (θ1: s³F x1, θ2: s F x1, θ3: s² F x1) and
// the filtered u, from row `skip` on (the filter's start-up left out).
struct Regression {
  MatrixXd phi;
  VectorXd target;
};

Regression filtered_regression(const MeasuredLog& log, double lambda) {
  // The filter's states z_i = s^i F x / λ^i (i = 0 … 3), so that every entry of A is of order λ
  // (the plain companion form has entries up to λ⁴, whose exponential loses the small ones).
  MatrixXd A = MatrixXd::Zero(4, 4);
  A(0, 1) = A(1, 2) = A(2, 3) = lambda;
  A.row(3) << -lambda, -4.0 * lambda, -6.0 * lambda, -4.0 * lambda;
  VectorXd B = VectorXd::Zero(4);
  B(3) = lambda;
  const detail::Discretised d = detail::discretise(A, B, log.period_s);
  const std::size_t n = log.u_V.size();
  const auto skip = std::min(
      n / 2, static_cast<std::size_t>(std::ceil(kFilterSettlingTimes / (lambda * log.period_s))));
  Regression r{MatrixXd(static_cast<Eigen::Index>(n - skip), 3),
               VectorXd(static_cast<Eigen::Index>(n - skip))};
  VectorXd zx = VectorXd::Zero(4), zu = VectorXd::Zero(4);
  const double x0 = log.x1_m.front();
  for (std::size_t k = 0; k < n; ++k) {
    if (k >= skip) {
      const auto row = static_cast<Eigen::Index>(k - skip);
      r.phi.row(row) << zx(3) * lambda * lambda * lambda, zx(1) * lambda, zx(2) * lambda * lambda;
      r.target(row) = zu(0);
    }
    if (k + 1 == n) break;
    const double x = log.x1_m[k] - x0, x_next = log.x1_m[k + 1] - x0;
    zx = d.phi * zx + d.held * x + d.ramp * (x_next - x);
    zu = d.phi * zu + d.held * log.u_V[k];
  }
  return r;
}

// The equation error leaves the filter's first 10/λ seconds out and needs as long again to
// regress on; a shorter record (or a period far below 1/λ) would leave only settling samples.
void refuse_record_shorter_than_the_filter(const MeasuredLog& log, double lambda,
                                           double bandwidth_Hz) {
  const double record_s = static_cast<double>(log.u_V.size() - 1) * log.period_s;
  if (!(lambda * record_s >= 2.0 * kFilterSettlingTimes)) {
    throw std::invalid_argument(
        log.source + ": the log is " + format_number(record_s) + " s long, shorter than " +
        format_number(2.0 * kFilterSettlingTimes / lambda) +
        " s, twice the settling time 10/lambda of the equation error's filter "
        "(filter_bandwidth_Hz = " +
        format_number(bandwidth_Hz) + "): a longer record or a higher filter_bandwidth_Hz");
  }
}

ThetaEstimate equation_error(const MeasuredLog& log, double lambda, double& condition) {
  const Regression r = filtered_regression(log, lambda);
  const VectorXd scale = r.phi.colwise().norm().transpose();
  if ((scale.array() <= 0.0).any()) {
    throw std::invalid_argument(log.source + ": x1 does not move: nothing to identify");
  }
  const MatrixXd scaled = r.phi * scale.cwiseInverse().asDiagonal();
  const Eigen::HouseholderQR<MatrixXd> qr(scaled);
  const MatrixXd R = qr.matrixQR().topLeftCorner(3, 3).triangularView<Eigen::Upper>();
  const Eigen::JacobiSVD<MatrixXd> svd(R);
  condition = svd.singularValues()(0) / svd.singularValues()(2);
  if (!(condition < 1e8)) {
    throw std::invalid_argument(
        log.source + ": the log does not excite the design model's three terms apart (condition " +
        format_number(condition) +
        " of the filtered regressors, expected below 1e8): a richer "
        "input (prbs, multisine) or a longer record");
  }
  const VectorXd beta = qr.solve(r.target);
  const VectorXd theta = beta.cwiseQuotient(scale);
  const double dof = static_cast<double>(r.target.size() - 3);
  const double sigma2 = (r.target - r.phi * theta).squaredNorm() / dof;
  const MatrixXd Rinv = R.inverse();
  const MatrixXd cov_scaled = Rinv * Rinv.transpose() * sigma2;
  const MatrixXd cov =
      scale.cwiseInverse().asDiagonal() * cov_scaled * scale.cwiseInverse().asDiagonal();
  return detail::estimate_of({theta(0), theta(1), theta(2)}, cov);
}

// The output error's residuals y − x̂1 and their Jacobian for Eigen's Levenberg–Marquardt.
// Parameters: ln(θi / θi,start) (i = 1, 2, 3), then x1(0) [µm], ẋ1(0) [mm/s], ẍ1(0) [m/s²].
struct OutputError : Eigen::DenseFunctor<double> {
  OutputError(const MeasuredLog& l, const Theta& s)
      : Eigen::DenseFunctor<double>(6, static_cast<int>(l.u_V.size())), log(&l), start(s) {}
  const MeasuredLog* log;
  Theta start;
  mutable int simulations = 0;

  static constexpr double kStateScale[3] = {1e-6, 1e-3, 1.0};
  Theta theta_of(const VectorXd& p) const {
    return {start.theta1 * std::exp(p(0)), start.theta2 * std::exp(p(1)),
            start.theta3 * std::exp(p(2))};
  }
  std::array<double, 3> state_of(const VectorXd& p) const {
    return {p(3) * kStateScale[0], p(4) * kStateScale[1], p(5) * kStateScale[2]};
  }
  int operator()(const VectorXd& p, VectorXd& residual) const {
    ++simulations;
    const std::vector<double> x = detail::simulate_design_model(theta_of(p), state_of(p), *log);
    for (Eigen::Index k = 0; k < residual.size(); ++k) {
      residual(k) = log->x1_m[static_cast<std::size_t>(k)] - x[static_cast<std::size_t>(k)];
    }
    return 0;
  }
  int df(const VectorXd& p, MatrixXd& jacobian) const {
    detail::central_difference_jacobian(*this, p, jacobian);
    return 0;
  }
};

}  // namespace

Identification identify_design_model(const MeasuredLog& log, const IdentifyOptions& options) {
  log.validate();
  options.validate(log.period_s);
  Identification id;
  const double lambda = 2.0 * std::numbers::pi * options.filter_bandwidth_Hz;
  refuse_record_shorter_than_the_filter(log, lambda, options.filter_bandwidth_Hz);
  id.equation_error = equation_error(log, lambda, id.regressor_condition);
  Theta start = id.equation_error.theta;
  if (!(start.theta1 > 0.0 && start.theta2 > 0.0)) {
    throw std::invalid_argument(
        log.source + ": the equation error gives theta1 = " + format_number(start.theta1) +
        ", theta2 = " + format_number(start.theta2) +
        ", not both positive: the log does not follow the design model (a plant "
        "resting against an end stop, x1 not in metres, or u_V and x1_m "
        "not of one run)");
  }
  if (!(start.theta3 > 0.0)) start.theta3 = 0.5 * std::sqrt(start.theta1 * start.theta2);

  OutputError f(log, start);
  VectorXd p = VectorXd::Zero(6);
  p(3) = log.x1_m.front() / OutputError::kStateScale[0];
  Eigen::LevenbergMarquardt<OutputError> lm(f);
  lm.setMaxfev(options.max_evaluations);
  const Eigen::LevenbergMarquardtSpace::Status status = lm.minimize(p);
  id.converged = status != Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation &&
                 status != Eigen::LevenbergMarquardtSpace::ImproperInputParameters;

  VectorXd residual(f.values());
  f(p, residual);
  MatrixXd J(f.values(), 6);
  f.df(p, J);
  id.evaluations = f.simulations;
  const auto N = static_cast<double>(residual.size());
  const double sigma2 = residual.squaredNorm() / (N - 6.0);
  const MatrixXd cov_p = (J.transpose() * J).inverse() * sigma2;
  const Theta theta = f.theta_of(p);
  const Eigen::Vector3d dtheta(theta.theta1, theta.theta2, theta.theta3);  // dθ/dq = θ
  const MatrixXd cov = dtheta.asDiagonal() * cov_p.topLeftCorner(3, 3) * dtheta.asDiagonal();
  id.output_error = detail::estimate_of(theta, cov);
  id.initial_state = f.state_of(p);
  id.confidence = options.confidence;
  id.z = normal_quantile_two_sided(options.confidence);

  id.simulated_x1_m = detail::simulate_design_model(theta, id.initial_state, log);
  detail::analyse_residuals(log, id);
  return id;
}

}  // namespace hyservo

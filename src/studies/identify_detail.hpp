// What identify.cpp and identify_results.cpp share: the exact discretisation of a linear system,
// the design model simulated over a log, estimates from a covariance, and the residual analysis.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "hyservo/studies/identify.hpp"

namespace hyservo::detail {

/// ż = A z + B w over one step T: z_{k+1} = Φ z_k + Γ_held w_k + Γ_ramp (w_{k+1} − w_k), exact
/// for w held (Γ_ramp unused) or linear between samples, from the exponential of the augmented
/// matrix [[A, B, 0], [0, 0, 1/T], [0, 0, 0]] T.
struct Discretised {
  Eigen::MatrixXd phi;
  Eigen::VectorXd held;
  Eigen::VectorXd ramp;
};
Discretised discretise(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, double T);

/// x1 of the design model (5) at every row of the log, from the state (x1, ẋ1, ẍ1) at t_0 under
/// the log's u held over each period.
std::vector<double> simulate_design_model(const Theta& theta, const std::array<double, 3>& state,
                                          const MeasuredLog& log);

/// The Jacobian of the residuals f(p) (f(p, r) fills r) by central differences of step 1e-6:
/// the parameters of both fits are of order one (logs of ratios, scaled offsets).
template <class F>
void central_difference_jacobian(const F& f, const Eigen::VectorXd& p, Eigen::MatrixXd& jacobian) {
  constexpr double h = 1e-6;
  Eigen::VectorXd plus(jacobian.rows()), minus(jacobian.rows());
  for (Eigen::Index j = 0; j < p.size(); ++j) {
    Eigen::VectorXd q = p;
    q(j) = p(j) + h;
    f(q, plus);
    q(j) = p(j) - h;
    f(q, minus);
    jacobian.col(j) = (plus - minus) / (2.0 * h);
  }
}

/// θ with its standard errors and correlations from its covariance (3 × 3).
ThetaEstimate estimate_of(const Theta& theta, const Eigen::MatrixXd& covariance);

/// The NRMSE fit, the residuals' rms, autocorrelation and cross-correlation with u, and the
/// whiteness verdicts, from id.simulated_x1_m.
void analyse_residuals(const MeasuredLog& log, Identification& id);

}  // namespace hyservo::detail

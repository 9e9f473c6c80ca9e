// The output-error fit of a scenario's own plant model to a log (identify.hpp's fit_plant).
#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/LevenbergMarquardt>

#include "hyservo/engine/plant_model.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "identify_detail.hpp"

namespace hyservo {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Residuals x1 − x̂1 of the plant with parameters start_i e^{p_i} and x1 offset p_last [µm].
struct PlantError : Eigen::DenseFunctor<double> {
  PlantError(const Scenario& s, const MeasuredLog& l, std::vector<double PlantParameters::*> m)
      : Eigen::DenseFunctor<double>(static_cast<int>(m.size()) + 1, static_cast<int>(l.u_V.size())),
        base(s),
        log(&l),
        members(std::move(m)) {
    base.simulation.period_s = l.period_s;
    base.simulation.horizon_s = l.period_s * static_cast<double>(l.u_V.size() - 1);
    for (const auto member : members) start.push_back(s.true_parameters.*member);
  }
  Scenario base;
  const MeasuredLog* log;
  std::vector<double PlantParameters::*> members;
  std::vector<double> start;
  mutable int simulations = 0;
  mutable std::string failure;

  PlantParameters parameters_of(const VectorXd& p) const {
    PlantParameters q = base.true_parameters;
    for (std::size_t i = 0; i < members.size(); ++i)
      q.*members[i] = start[i] * std::exp(p(static_cast<Eigen::Index>(i)));
    return q;
  }
  // x1 at every row; false (with `failure`) when the plant cannot be built or stops.
  bool simulate(const VectorXd& p, std::vector<double>& x) const {
    ++simulations;
    x.assign(log->u_V.size(), 0.0);
    try {
      Scenario trial = base;
      trial.true_parameters = parameters_of(p);
      const PlantModel plant = make_plant(trial);
      // A trial too stiff for the period (a search step far out) is refused as a run would be,
      // not integrated with an enormous number of substeps.
      check_substeps(plant, base.simulation);
      const std::unique_ptr<OpenLoopPlant> open = plant.open_loop(Disturbance{}, base.simulation);
      const double offset = 1e-6 * p(p.size() - 1);
      for (std::size_t k = 0; k < x.size(); ++k) {
        x[k] = open->measure(0.0).x1_m + offset;
        if (k + 1 < x.size() && !open->advance(log->u_V[k], 0.0)) {
          failure = open->failure();
          return false;
        }
      }
    } catch (const std::exception& e) {
      failure = e.what();
      return false;
    }
    return true;
  }
  int operator()(const VectorXd& p, VectorXd& residual) const {
    std::vector<double> x;
    const bool ok = simulate(p, x);
    for (Eigen::Index k = 0; k < residual.size(); ++k) {
      // A plant that stops is a large residual, so that the search turns back.
      residual(k) =
          ok ? log->x1_m[static_cast<std::size_t>(k)] - x[static_cast<std::size_t>(k)] : 1.0;
    }
    return 0;
  }
  int df(const VectorXd& p, MatrixXd& jacobian) const {
    detail::central_difference_jacobian(*this, p, jacobian);
    return 0;
  }
};

}  // namespace

PlantFit fit_plant(const Scenario& s, const MeasuredLog& log, const std::vector<std::string>& names,
                   const IdentifyOptions& options) {
  log.validate();
  options.validate(log.period_s);
  std::vector<double PlantParameters::*> members;
  for (const std::string& n : names) {
    double PlantParameters::*m = plant_parameter(n);
    if (m == nullptr || !(s.true_parameters.*m > 0.0)) {
      throw std::invalid_argument("fit_plant: '" + n +
                                  "' is not a positive plant parameter of the scenario");
    }
    members.push_back(m);
  }
  PlantError f(s, log, members);
  VectorXd p = VectorXd::Zero(f.inputs());
  std::vector<double> x;
  if (!f.simulate(p, x)) {
    throw std::invalid_argument(log.source + ": the scenario's plant (" + s.plant_model +
                                ") stops under the log's u with its own values: " + f.failure);
  }
  p(p.size() - 1) = 1e6 * (log.x1_m.front() - x.front());
  Eigen::LevenbergMarquardt<PlantError> lm(f);
  lm.setMaxfev(options.max_evaluations);
  const auto status = lm.minimize(p);
  PlantFit fit;
  fit.model = s.plant_model;
  fit.names = names;
  fit.converged = status != Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation &&
                  status != Eigen::LevenbergMarquardtSpace::ImproperInputParameters;
  VectorXd residual(f.values());
  f(p, residual);
  MatrixXd J(f.values(), f.inputs());
  f.df(p, J);
  fit.evaluations = f.simulations;
  const auto N = static_cast<double>(residual.size());
  const MatrixXd cov = (J.transpose() * J).inverse() *
                       (residual.squaredNorm() / (N - static_cast<double>(J.cols())));
  const PlantParameters fitted = f.parameters_of(p);
  const auto n = names.size();
  fit.correlation.assign(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    fit.values.push_back(fitted.*members[i]);
    fit.standard_errors.push_back(fit.values.back() * std::sqrt(cov(ii, ii)));  // dv/dp = v
    for (std::size_t j = 0; j < n; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      fit.correlation[i][j] = cov(ii, jj) / std::sqrt(cov(ii, ii) * cov(jj, jj));
    }
  }
  fit.x1_offset_m = 1e-6 * p(p.size() - 1);
  fit.checks.confidence = options.confidence;
  fit.checks.z = normal_quantile_two_sided(options.confidence);
  f.simulate(p, fit.checks.simulated_x1_m);
  detail::analyse_residuals(log, fit.checks);
  return fit;
}

}  // namespace hyservo

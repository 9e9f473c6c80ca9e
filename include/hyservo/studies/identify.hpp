// Identification of the design model (5) from a measured log (`hyservo identify`,
// docs/identification.md): θ = (θ1, θ2, θ3) of
//     θ1 x⃛1 + θ3 ẍ1 + θ2 ẋ1 = u                                   (the design model, Δ = 0)
// from the valve command u_k (held over [t_k, t_{k+1})) and the measured position x1 at t_k.
//   1. Equation error: u and x1 through the same state-variable filter F(s) = λ⁴/(s + λ)⁴
//      (x1 taken as linear between samples, u as held), so that s F x1, s² F x1, s³ F x1 are
//      exact filtered derivatives, and (5) holds for the filtered signals: F u = θ1 s³F x1 +
//      θ2 s F x1 + θ3 s² F x1, solved by least squares. Noise on x1 enters the regressors, so this
//      estimate is biased; it is the start of step 2.
//   2. Output error: the design model simulated from the log's u (exactly discretised for a held
//      input) with its initial state (x1, ẋ1, ẍ1 at t_0) free, fitted to the measured x1 by
//      Levenberg–Marquardt (Eigen's MINPACK port), θ in log scale. With white measurement
//      Gaussian noise this is the maximum-likelihood estimate; its standard errors are σ̂
//      √diag((JᵀJ)⁻¹) with J the output's sensitivity to the parameters and σ̂² = SSR / (N − 6).
// Then, in MATLAB's terms: the NRMSE fit (`compare`) and the residuals' autocorrelation and
// cross-correlation with u at lags up to 25 against the 99 % band ±2.58/√N (`resid`).
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hyservo/core/fields.hpp"
#include "hyservo/core/parameters.hpp"
#include "hyservo/engine/simulation_config.hpp"

namespace hyservo {

struct Scenario;

/// A log: u_k and the measured x1 at t_k = t_0 + k T (uniform), and optionally P_L and f.
struct MeasuredLog {
  std::string source;  ///< the file, or what made it
  double period_s = 0.0;
  std::vector<double> u_V;
  std::vector<double> x1_m;
  std::vector<double> pL_Pa;  ///< empty if not logged
  std::vector<double> f_N;    ///< empty if not logged
  /// Throws std::invalid_argument naming what is wrong: fewer than kMinLogRows rows, columns of
  /// different lengths, a value not finite, a period not positive, u constant.
  void validate() const;
};
inline constexpr std::size_t kMinLogRows = 200;

/// Reads a log CSV (columns time_s, u_V, x1_m; pL_Pa and f_N if present; the run CSV's names and
/// units), uniformly sampled. Throws std::invalid_argument "PATH: what is wrong".
MeasuredLog read_log(const std::filesystem::path& path);
/// The log as CSV (time_s from 0, u_V, x1_m, then pL_Pa and f_N where logged), written to `os`
/// row by row; without `with_response` only time_s and u_V (an excitation for a rig to play).
void write_log_csv(std::ostream& os, const MeasuredLog& log, bool with_response = true);

/// The log a rig would record when `u` (one value a controller period, excitation_signal()) is
/// played open loop on the scenario's true plant from its initial state, unloaded or (`loaded`)
/// with the scenario's force: x1 at each t_k through the scenario's [sensors] (noise and
/// quantisation of x1 as a closed loop measures it), P_L and f exact. Stops early, with a shorter
/// log, if the plant leaves its envelope (failure says why).
MeasuredLog excitation_log(const Scenario& s, const std::vector<double>& u, std::string* failure,
                           bool loaded = false);

/// The log of a closed-loop experiment: the scenario's `controller` holds the initial position
/// (a constant reference) on the scenario's true plant, unloaded, while `w` (one value a period,
/// excitation_signal()) is added to its command; the log holds the input the valve got (the sum,
/// limited to u_sat) and x1 through the scenario's [sensors]. In closed loop u depends on the
/// past measurement noise through the controller (docs/identification.md). Stops early, with a
/// shorter log, if the run fails (failure says why).
MeasuredLog closed_loop_excitation_log(const Scenario& s, const std::string& controller,
                                       const std::vector<double>& w, std::string* failure);

struct IdentifyOptions {
  double filter_bandwidth_Hz = 250.0;  ///< λ / 2π of the equation error's filter
  double confidence = 0.95;            ///< the level of the intervals and of the [uncertainty] box
  int max_evaluations = 400;           ///< output-error simulations at most
  void validate(double period_s) const;
};

inline constexpr Field<IdentifyOptions> kIdentifyFields[] = {
    {{"filter_bandwidth_Hz", "Hz", Range::positive(), kStructDefault,
      "lambda / 2 pi of the equation error's filter lambda^4 / (s + lambda)^4 (at most 0.25 / T)"},
     &IdentifyOptions::filter_bandwidth_Hz},
    {{"confidence", "", Range{0.5, 1.0, false, true}, kStructDefault,
      "level of the confidence intervals and of the [uncertainty] box"},
     &IdentifyOptions::confidence},
    {{"max_evaluations", "", Range::closed(20, 1e5), kStructDefault,
      "output error: simulations of the log at most", TuneScale::none, false, FieldKind::integer},
     &IdentifyOptions::max_evaluations},
};

/// An estimate of θ: the values, their standard errors and correlations (θ1, θ2, θ3 order).
struct ThetaEstimate {
  Theta theta;
  Theta standard_error;
  std::array<std::array<double, 3>, 3> correlation{};
};

struct Identification {
  ThetaEstimate equation_error;
  ThetaEstimate output_error;
  std::array<double, 3> initial_state{};  ///< x1, ẋ1, ẍ1 at t_0 (output error)
  double z = 0.0;                         ///< the two-sided normal quantile of `confidence`
  double confidence = 0.0;
  double nrmse_fit_percent = 0.0;  ///< 100 (1 − ‖x1 − x̂1‖ / ‖x1 − mean x1‖)
  double residual_rms_m = 0.0;
  std::vector<double> simulated_x1_m;              ///< x̂1 at every row
  std::vector<double> residual_autocorrelation;    ///< lags 0 … 25, r(0) = 1
  std::vector<double> residual_input_correlation;  ///< lags −25 … 25 (u leading at > 0)
  double correlation_band = 0.0;                   ///< 2.58 / √N
  bool residuals_white = false;        ///< every autocorrelation at lags 1 … 25 inside the band
  bool residuals_independent = false;  ///< every cross-correlation inside the band
  double regressor_condition = 0.0;    ///< of the equation error's column-scaled regressors
  int evaluations = 0;                 ///< output-error simulations used
  bool converged = false;
};

/// θ of (5) from the log. Throws std::invalid_argument when the log is invalid, the filter's
/// bandwidth is beyond 0.25 / T, or the log does not excite the three terms apart (the scaled
/// regressors' condition number over 1e8).
Identification identify_design_model(const MeasuredLog& log, const IdentifyOptions& options = {});

/// The output-error fit of the scenario's own plant model (its [plant] model with its options):
/// the [plant] parameters named (each a plant parameter key, such as mass_kg) and an offset of
/// x1, the others as the scenario has them, fitted to the log's x1 with the log's u played open
/// loop from the scenario's initial state and unloaded (the plant alone, open_loop.hpp, at the
/// log's period), by Levenberg–Marquardt in log scale; standard errors as for θ.
struct PlantFit {
  std::string model;
  std::vector<std::string> names;
  std::vector<double> values;
  std::vector<double> standard_errors;
  std::vector<std::vector<double>> correlation;
  double x1_offset_m = 0.0;
  Identification checks;  ///< only its fit, residual and correlation fields are set
  int evaluations = 0;
  bool converged = false;
};
/// The parameters that u and x1 determine when A, V_t, β_e and k_t are known.
inline const std::vector<std::string> kDefaultPlantFitNames = {
    "mass_kg", "viscous_friction_N_s_per_m", "flow_gain_m3_per_s_V"};
/// Fits `names` of s's true plant, started from s's values. Throws std::invalid_argument for a
/// name that is not a plant parameter, an invalid log, or a plant that leaves its envelope under
/// the start values.
PlantFit fit_plant(const Scenario& s, const MeasuredLog& log,
                   const std::vector<std::string>& names = kDefaultPlantFitNames,
                   const IdentifyOptions& options = {});

/// The plant fit as JSON (identify.json's "plant_fit"): each parameter's value, standard error and
/// interval, the correlations, the offset, the fit and residual tests, and `set`: the values as
/// `hyservo run --set` takes them ("plant.mass_kg=30.0002").
nlohmann::json plant_fit_json(const PlantFit& fit);
/// The plant fit as comment lines for identified.toml (its values belong in the scenario's own
/// [plant] table, which a fragment cannot add to).
std::string plant_fit_comment(const PlantFit& fit);

/// The two-sided standard normal quantile of `level` (0.95 → 1.95996).
double normal_quantile_two_sided(double level);

/// The physical m, B and k_g that give θ with A, V_t, β_e and k_t as in `fixed` (every θi is
/// linear in m/k_g, B/k_g and 1/k_g): θ1 = m c/(A k_g), θ3 = (k_t m + B c)/(A k_g),
/// θ2 = (A + k_t B/A)/k_g with c = V_t/(4 β_e). Throws std::invalid_argument if θ needs m, B or
/// k_g outside their ranges (such as B < 0: more damping than k_t alone gives is not there).
PlantParameters physical_from_theta(const Theta& theta, const PlantParameters& fixed);

/// The identified scenario fragment: a comment block with θ and the fit, `[nominal]` with the m,
/// B and k_g of physical_from_theta() for the scenario's A, V_t, β_e and k_t, and
/// `[uncertainty.plant]` half-widths from the intervals (z standard errors, relative).
std::string identified_fragment(const Identification& id, const PlantParameters& fixed,
                                const std::string& log_source);

/// The estimates, intervals, correlations, fit and residual tests as JSON (identify.json).
nlohmann::json identification_json(const Identification& id, const MeasuredLog& log);
/// time_s, u_V, x1_m, x1_model_m, residual_m at every row (fit.csv).
std::string identification_fit_csv(const Identification& id, const MeasuredLog& log);

}  // namespace hyservo

// The frequency response of a loop measured on the simulation, as a rig's engineer measures it:
// a sine injected at the plant input, one frequency at a time (a stepped sine, MATLAB's
// "sinestream"), on the nonlinear sampled-data loop as simulated — any plant model, any
// controller, plugins and Python controllers included. docs/analysis.md.
//
// At each frequency the loop holds the scenario's initial position (a constant reference, no
// force disturbance), the plant gets u = sat(c + w) with w_k = a sin(2π f k T_s), and after the
// settling time two windows of an integer number of cycles are recorded. The DFT at f of the
// last window gives P = x1/u, L = −c/u, S = u/w and T = −c/w (theory/loop.hpp); the change from
// the window before says whether the loop had settled, and the harmonics 2–5 of c against its
// fundamental (the distortion) how far from linear the loop is at that amplitude.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/loop.hpp"

namespace hyservo {

struct FrequencyResponseOptions {
  double amplitude_V = 0.01;  ///< a of the injected sine
  double from_Hz = 1.0;       ///< first frequency
  double to_Hz = 1000.0;      ///< last (at most highest_analysed_Hz(T_s))
  int per_decade = 10;        ///< frequencies per decade, log-spaced
  double settle_s = 5.0;      ///< time before the windows (plus two cycles)
  double window_s = 1.0;      ///< shortest window (at least four cycles)
  /// Measure again where the margins are read: each crossover and the bandwidth by the secant
  /// (three steps), the peak of |S| by a golden-section search: about 35 more runs.
  bool refine_margins = true;
  /// The most controller periods one frequency's run may take (settle_s, two cycles and two
  /// windows at from_Hz): its signals are held for the transform (about 320 MB at this bound).
  static constexpr double kMaxPeriodsPerFrequency = 1e7;
  /// Throws std::invalid_argument naming the first option out of range for a loop of
  /// controller period `period_s` whose valve limit is `u_sat_V` (the sine stays below it).
  void validate(double period_s, double u_sat_V) const;
};

/// One measured frequency.
struct MeasuredResponse {
  LoopResponse response;    ///< at response.f_Hz, the frequency the window fits exactly
  double distortion = 0.0;  ///< √(Σ_{h=2..5} |C(h f)|²) / |C(f)|
  double transient = 0.0;   ///< |L_last − L_before| / |L_last| between the two windows
  double peak_u_V = 0.0;    ///< max |u| in the windows (u_sat reached: saturated)
};

struct FrequencyResponse {
  std::string controller;
  double amplitude_V = 0.0;
  double position_m = 0.0;
  std::vector<MeasuredResponse> points;  ///< the grid, by frequency
  LoopMargins margins;                   ///< from the grid, measured again where read if asked
  bool completed = true;                 ///< false: a run stopped (failure says why)
  std::string failure;
};

/// The response of `controller` on `s`'s true plant. Throws std::invalid_argument for bad
/// options or an unknown controller.
FrequencyResponse estimate_frequency_response(const Scenario& s, std::string_view controller,
                                              const FrequencyResponseOptions& options);
/// The same for a controller object (a Python controller, one built by hand): reset and run once
/// per frequency; it must not be stepped elsewhere meanwhile.
FrequencyResponse estimate_frequency_response(const Scenario& s, Controller& controller,
                                              const FrequencyResponseOptions& options);

/// The measured response beside the closed form of the linearised loop (theory/loop.hpp), where
/// the controller offers a linearisation.
struct LoopAnalysis {
  FrequencyResponse measured;
  std::optional<LinearLoop> model;
  std::vector<LoopResponse> model_points;  ///< the closed form at the measured frequencies
  std::optional<LoopMargins> model_margins;
  std::string model_missing;  ///< why there is no closed form (empty when there is)
};
/// estimate_frequency_response() and, where the controller offers it, the closed form (its
/// margins from a grid of 400 points a decade over the same frequencies).
LoopAnalysis analyse_loop(const Scenario& s, std::string_view controller,
                          const FrequencyResponseOptions& options);

/// One row per controller and frequency: f_Hz, the measured |P|, ∠P, |L|, ∠L, |S|, |T|, ∠T, the
/// distortion, the transient, the peak |u| and, where there is a closed form, its |L| and ∠L
/// (empty otherwise). Phases in degrees.
std::string frequency_response_csv(const std::vector<LoopAnalysis>& a);
/// The options, and per controller its margins measured and in closed form and the points.
nlohmann::json frequency_response_json(const Scenario& s, const FrequencyResponseOptions& o,
                                       const std::vector<LoopAnalysis>& a);
/// The margins as a table for the terminal.
std::string frequency_response_table(const std::vector<LoopAnalysis>& a);

/// One frequency (snapped to the nearest that a whole number of cycles fits in a window).
MeasuredResponse measure_frequency(const Scenario& s, std::string_view controller,
                                   const FrequencyResponseOptions& options, double f_Hz);
MeasuredResponse measure_frequency(const Scenario& s, Controller& controller,
                                   const FrequencyResponseOptions& options, double f_Hz);

}  // namespace hyservo

// [trajectory] and the data files that a trajectory or a [[disturbance]] reads: a reference or a
// force given as samples in a CSV file.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/scenario/data_file.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "toml_reader.hpp"

namespace hyservo::detail {
namespace {

// The file `key` names (relative to the scenario file's folder when that is a file), read as a
// header of column names and rows of numbers ('#' lines are comments).
DataColumns read_columns(Reader& r, std::string_view key) {
  const toml::node* n = r.node(key);
  if (!n) r.fail_missing(key, " (a CSV file's path)");
  const auto given = n->value_exact<std::string>();
  if (!given || given->empty())
    r.fail_at(n->source(), key, " = " + describe(*n) + ": expected a path");
  std::filesystem::path path(*given);
  std::error_code ec;
  if (path.is_relative() && std::filesystem::is_regular_file(r.file(), ec)) {
    path = std::filesystem::path(r.file()).parent_path() / path;
  }
  try {
    return read_data_columns(path);
  } catch (const std::invalid_argument& e) {
    r.fail_at(n->source(), key, " = \"" + *given + "\": " + e.what());
  }
}

// Fornberg's weights: w[k][j] such that Σ_j w[k][j] f(x_j) is the k-th derivative at z of the
// polynomial through the points (x_j, f(x_j)), k = 0 … 3 (B. Fornberg, Math. Comp. 51, 1988).
std::vector<std::array<double, 4>> fornberg_weights(double z, const std::vector<double>& x) {
  const std::size_t n = x.size();
  std::vector<std::array<double, 4>> w(n, std::array<double, 4>{});
  double c1 = 1.0, c4 = x[0] - z;
  w[0][0] = 1.0;
  for (std::size_t i = 1; i < n; ++i) {
    const std::size_t mn = std::min<std::size_t>(i, 3);
    double c2 = 1.0;
    const double c5 = c4;
    c4 = x[i] - z;
    for (std::size_t j = 0; j < i; ++j) {
      const double c3 = x[i] - x[j];
      c2 *= c3;
      if (j == i - 1) {
        for (std::size_t k = mn; k >= 1; --k) {
          w[i][k] = c1 * (static_cast<double>(k) * w[i - 1][k - 1] - c5 * w[i - 1][k]) / c2;
        }
        w[i][0] = -c1 * c5 * w[i - 1][0] / c2;
      }
      for (std::size_t k = mn; k >= 1; --k) {
        w[j][k] = (c4 * w[j][k] - static_cast<double>(k) * w[j][k - 1]) / c3;
      }
      w[j][0] = c4 * w[j][0] / c3;
    }
    c1 = c2;
  }
  return w;
}

// ẋ, ẍ, x⃛ at each sample: the derivatives there of the degree-6 polynomial through the 7
// nearest samples (all of them when there are fewer), step h.
std::vector<std::array<double, 3>> sample_derivatives(const std::vector<double>& x, double h) {
  const std::size_t n = x.size(), width = std::min<std::size_t>(7, n);
  std::vector<double> offsets(width);
  std::vector<std::array<double, 3>> d(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t first = std::min(i >= width / 2 ? i - width / 2 : 0, n - width);
    for (std::size_t j = 0; j < width; ++j) {
      offsets[j] = static_cast<double>(first + j) - static_cast<double>(i);
    }
    const std::vector<std::array<double, 4>> w = fornberg_weights(0.0, offsets);
    for (std::size_t k = 1; k <= 3; ++k) {
      double sum = 0.0;
      for (std::size_t j = 0; j < width; ++j) sum += w[j][k] * x[first + j];
      d[i][k - 1] = sum / std::pow(h, static_cast<double>(k));
    }
  }
  return d;
}

// The reference of samples x every `step` from t = 0, the derivatives given or computed.
SampledTrajectory sampled_reference(double step, const std::vector<double>& x,
                                    const std::vector<double>* v, const std::vector<double>* a,
                                    const std::vector<double>* j) {
  const std::vector<std::array<double, 3>> d = sample_derivatives(x, step);
  std::vector<ReferenceSample> samples(x.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i] = {x[i], v ? (*v)[i] : d[i][0], a ? (*a)[i] : d[i][1], j ? (*j)[i] : d[i][2]};
  }
  return SampledTrajectory(step, std::move(samples));
}

// The file's columns, which must include time_s (uniformly spaced) and
// `value` (`expected` says which columns it reads), with its step and its start.
struct TimeSeries {
  DataColumns columns;
  const std::vector<double>* values = nullptr;
  double step_s = 0.0;
  double start_s = 0.0;
};

TimeSeries read_time_series(Reader& r, const std::string& value, const std::string& expected) {
  TimeSeries s{read_columns(r, "file")};
  auto fail = [&](const std::string& what) {
    r.fail_at(r.node("file")->source(), "file", ": " + s.columns.path + ": " + what);
  };
  const std::vector<double>* t = s.columns.find("time_s");
  s.values = s.columns.find(value);
  if (!t || !s.values) fail("expected columns " + expected);
  try {
    s.step_s = uniform_step(*t);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  s.start_s = t->front();
  return s;
}

[[noreturn]] void fail_file(Reader& r, const TimeSeries& s, const std::string& what) {
  r.fail_at(r.node("file")->source(), "file", ": " + s.columns.path + ": " + what);
}

// An array of two samples or more.
std::vector<double> read_samples(Reader& r, std::string_view key, const Bounds& range) {
  std::vector<double> x = read_numbers(r, key, range, std::nullopt);
  if (x.size() < 2) r.fail_at(r.node(key)->source(), key, ": expected two samples or more");
  return x;
}

SampledTrajectory read_reference_file(Reader& r) {
  const TimeSeries s =
      read_time_series(r, "x_m", "time_s and x_m (optionally v_m_per_s, a_m_per_s2, j_m_per_s3)");
  if (s.start_s != 0.0)
    fail_file(r, s, "time_s must start at 0 (it starts at " + fmt_number(s.start_s) + ")");
  return sampled_reference(s.step_s, *s.values, s.columns.find("v_m_per_s"),
                           s.columns.find("a_m_per_s2"), s.columns.find("j_m_per_s3"));
}

// type = "samples": x_m (and optional derivative arrays) every step_s from t = 0, in the file.
SampledTrajectory read_reference_samples(Reader& r) {
  const double step = r.number("step_s", positive("s"));
  const Bounds any{-kInf, kInf, false, {}};
  const std::vector<double> x = read_samples(r, "x_m", any);
  std::optional<std::vector<double>> d[3];
  const char* keys[3] = {"v_m_per_s", "a_m_per_s2", "j_m_per_s3"};
  for (int n = 0; n < 3; ++n) {
    if (r.has(keys[n])) d[n] = read_numbers(r, keys[n], any, x.size());
  }
  auto given = [&](int n) { return d[n] ? &*d[n] : nullptr; };
  return sampled_reference(step, x, given(0), given(1), given(2));
}

MultisineTrajectory read_multisine(Reader& r) {
  MultisineTrajectory m;
  m.offset_m = r.number("offset_m", Bounds{-kInf, kInf, false, "m"}, 0.0);
  m.amplitudes_m = read_numbers(r, "amplitudes_m", Bounds{-kInf, kInf, false, "m"}, std::nullopt);
  const std::size_t n = m.amplitudes_m.size();
  m.frequencies_Hz = read_numbers(r, "frequencies_Hz", positive("Hz"), n);
  if (r.has("phases_rad")) {
    m.phases_rad = read_numbers(r, "phases_rad", Bounds{-kInf, kInf, false, "rad"}, n);
  } else {
    // Schroeder's phases φ_k = −π k (k − 1) / n, k = 1 … n: a low crest factor.
    for (std::size_t k = 1; k <= n; ++k) {
      m.phases_rad.push_back(-M_PI * static_cast<double>(k * (k - 1)) / static_cast<double>(n));
    }
  }
  return m;
}

}  // namespace

SampledForceDisturbance read_force_file(Reader& r) {
  const TimeSeries s = read_time_series(r, "f_N", "time_s and f_N");
  SampledForceDisturbance d;
  d.step_s = s.step_s;
  d.start_s = s.start_s;
  if (d.start_s < 0.0) fail_file(r, s, "time_s must start at 0 or later");
  d.scale = r.number("scale", Bounds{-kInf, kInf, false, "(factor)"}, 1.0);
  d.samples_N = std::make_shared<const std::vector<double>>(*s.values);
  return d;
}

SampledForceDisturbance read_force_samples(Reader& r) {
  SampledForceDisturbance d;
  d.step_s = r.number("step_s", positive("s"));
  d.samples_N = std::make_shared<const std::vector<double>>(
      read_samples(r, "f_N", Bounds{-kInf, kInf, false, "N"}));
  d.start_s = r.number("start_s", non_negative("s"), 0.0);
  d.scale = r.number("scale", Bounds{-kInf, kInf, false, "(factor)"}, 1.0);
  return d;
}

Trajectory read_trajectory(Reader& r) {
  const std::string type = r.string("type", std::nullopt,
                                    {"sine_ramp", "point_to_point", "sine", "constant", "step",
                                     "square", "chirp", "multisine", "file", "samples"});
  const Bounds metres{-kInf, kInf, false, "m"};
  Trajectory t;
  if (type == "sine_ramp") {
    SineRampTrajectory s;
    s.amplitude_m = r.number("amplitude_m", non_negative("m"));
    s.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    s.ramp_rate_per_s2 = r.number("ramp_rate_per_s2", non_negative("1/s^2"));
    t = s;
  } else if (type == "point_to_point") {
    PointToPointTrajectory s;
    s.amplitude_m = r.number("amplitude_m", metres);
    s.move_time_s = r.number("move_time_s", positive("s"));
    s.dwell_time_s = r.number("dwell_time_s", non_negative("s"));
    t = s;
  } else if (type == "sine") {
    SineTrajectory s;
    s.amplitude_m = r.number("amplitude_m", metres);
    s.angular_frequency_rad_per_s = 2.0 * M_PI / r.number("period_s", positive("s"));
    s.phase_rad = r.number("phase_rad", Bounds{-kInf, kInf, false, "rad"}, 0.0);
    s.offset_m = r.number("offset_m", metres, 0.0);
    t = s;
  } else if (type == "constant") {
    t = ConstantTrajectory{r.number("position_m", metres)};
  } else if (type == "step") {
    StepTrajectory s;
    s.initial_m = r.number("initial_m", metres, 0.0);
    s.final_m = r.number("final_m", metres);
    s.start_s = r.number("start_s", non_negative("s"), 0.0);
    s.transition_s = r.number("transition_s", positive("s"), 0.01);
    t = s;
  } else if (type == "square") {
    SquareTrajectory s;
    s.low_m = r.number("low_m", metres, 0.0);
    s.high_m = r.number("high_m", metres);
    s.period_s = r.number("period_s", positive("s"));
    s.transition_s =
        r.number("transition_s", Bounds{0.0, s.period_s / 2.0, true, "s (<= period_s / 2)"},
                 std::min(0.01, s.period_s / 2.0));
    t = s;
  } else if (type == "chirp") {
    ChirpTrajectory s;
    s.amplitude_m = r.number("amplitude_m", metres);
    s.offset_m = r.number("offset_m", metres, 0.0);
    s.start_frequency_Hz = r.number("start_frequency_Hz", positive("Hz"));
    s.end_frequency_Hz = r.number("end_frequency_Hz", positive("Hz"));
    s.duration_s = r.number("duration_s", positive("s"));
    s.logarithmic =
        r.string("sweep", std::string("linear"), {"linear", "logarithmic"}) == "logarithmic";
    t = s;
  } else if (type == "multisine") {
    t = read_multisine(r);
  } else {
    t = type == "file" ? read_reference_file(r) : read_reference_samples(r);
  }
  r.finish();
  return t;
}

}  // namespace hyservo::detail

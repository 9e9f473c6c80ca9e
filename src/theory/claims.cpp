#include "hyservo/theory/claims.hpp"

#include <cstdio>

namespace hyservo {
namespace {

std::string num(double v, const char* unit = "") {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g%s%s", v, *unit ? " " : "", unit);
  return buf;
}

std::string mm(double v_m) {
  return num(v_m * 1e3, "mm");
}

const SimulationResult* find(const std::vector<SimulationResult>& runs, const char* name) {
  for (const auto& r : runs) {
    if (r.controller == name) return &r;
  }
  return nullptr;
}

ClaimVerdict claim(const char* id, const char* text, const char* criterion) {
  ClaimVerdict c;
  c.id = id;
  c.claim = text;
  c.criterion = criterion;
  return c;
}

Verdict verdict(bool holds) {
  return holds ? Verdict::holds : Verdict::fails;
}

}  // namespace

const char* verdict_name(Verdict v) noexcept {
  switch (v) {
    case Verdict::holds:
      return "holds";
    case Verdict::fails:
      return "fails";
    default:
      return "not evaluated";
  }
}

namespace {

// Why a controller's windowed metrics are empty: no window, or no period before it or in it.
std::string no_window(const Scenario& s) {
  return s.disturbance.window()
             ? "not applicable: the run has no period before the disturbance window or none in it"
             : "no disturbance window in this scenario";
}

ClaimVerdict claim1(const SimulationResult* sr, double usat) {
  ClaimVerdict c1 = claim("1", "SRISE keeps |u| <= u_sat at all times",
                          "max |u_cmd| of SRISE <= u_sat over the whole run");
  if (sr) {
    const Metrics& m = sr->metrics;
    c1.verdict = verdict(m.max_abs_u_cmd_V <= usat && sr->completed);
    c1.evidence = "max |u_cmd| = " + num(m.max_abs_u_cmd_V, "V") + " vs u_sat = " + num(usat, "V") +
                  "; " + num(100 * m.saturated_fraction) + " % of periods above u_sat";
  } else {
    c1.evidence = "no SRISE run";
  }
  return c1;
}

ClaimVerdict claim2(const Scenario& s, const SimulationResult* ri) {
  ClaimVerdict c2 = claim("2", "RISE reaches the saturation limit when the disturbance acts",
                          "RISE |u_cmd| > u_sat within the disturbance window (+0.5 s) and "
                          "never before it");
  if (ri && ri->metrics.saturated_fraction_disturbance &&
      ri->metrics.saturated_fraction_before_disturbance) {
    const Metrics& m = ri->metrics;
    const double during = *m.saturated_fraction_disturbance;
    const double before = *m.saturated_fraction_before_disturbance;
    c2.verdict = verdict(during > 0.0 && before == 0.0);
    c2.evidence = "saturated in " + num(100 * before) + " % of the periods before the window, " +
                  num(100 * during) + " % in it; first at " +
                  (m.first_saturation_s ? num(*m.first_saturation_s, "s") : std::string("never")) +
                  "; max |u_cmd| = " + num(m.max_abs_u_cmd_V, "V");
  } else {
    c2.evidence = ri ? no_window(s) : "no RISE run";
  }
  return c2;
}

ClaimVerdict claim3(const SimulationResult* sr, const SimulationResult* ri) {
  ClaimVerdict c3 = claim("3", "SRISE's tracking error is significantly smaller than RISE's",
                          "SRISE max |z1| and rms z1 both <= 0.5 x RISE's");
  if (sr && ri) {
    const Metrics &a = sr->metrics, &b = ri->metrics;
    c3.verdict = verdict(a.max_abs_error_m <= 0.5 * b.max_abs_error_m &&
                         a.rms_error_m <= 0.5 * b.rms_error_m);
    c3.evidence = "max |z1|: SRISE " + mm(a.max_abs_error_m) + ", RISE " + mm(b.max_abs_error_m) +
                  " (ratio " + num(a.max_abs_error_m / b.max_abs_error_m) + "); rms: SRISE " +
                  mm(a.rms_error_m) + ", RISE " + mm(b.rms_error_m) + " (ratio " +
                  num(a.rms_error_m / b.rms_error_m) + ")";
  } else {
    c3.evidence = "needs both SRISE and RISE runs";
  }
  return c3;
}

ClaimVerdict claim4(const Scenario& s, const SimulationResult* sr, const SimulationResult* ri) {
  ClaimVerdict c4 =
      claim("4", "Under the disturbance SRISE's error shows no fluctuations, RISE's does",
            "SRISE max |z1| in the window (+0.5 s) <= 2 x its max before the window, "
            "and RISE's > 2 x its own");
  auto windowed = [](const Metrics& m) {
    return m.max_abs_error_disturbance_m && m.max_abs_error_before_disturbance_m;
  };
  if (sr && ri && windowed(sr->metrics) && windowed(ri->metrics)) {
    const Metrics &a = sr->metrics, &b = ri->metrics;
    const double ra = *a.max_abs_error_disturbance_m / *a.max_abs_error_before_disturbance_m;
    const double rb = *b.max_abs_error_disturbance_m / *b.max_abs_error_before_disturbance_m;
    c4.verdict = verdict(ra <= 2.0 && rb > 2.0);
    c4.evidence = "SRISE " + mm(*a.max_abs_error_before_disturbance_m) + " before, " +
                  mm(*a.max_abs_error_disturbance_m) + " in the window (x" + num(ra) + "); RISE " +
                  mm(*b.max_abs_error_before_disturbance_m) + " before, " +
                  mm(*b.max_abs_error_disturbance_m) + " in the window (x" + num(rb) + ")";
  } else {
    c4.evidence = (sr && ri) ? no_window(s) : "needs both SRISE and RISE runs";
  }
  return c4;
}

ClaimVerdict claim5a(const SimulationResult* sr, const SimulationResult* ri) {
  ClaimVerdict c5 = claim("5a", "Asymptotic tracking: the error decays (z1 -> 0)",
                          "max |z1| over the last 5 s <= 10 % of the run's max |z1|, for both "
                          "controllers");
  if (sr && ri && !(sr->metrics.max_abs_error_final_m && ri->metrics.max_abs_error_final_m)) {
    c5.evidence =
        "not applicable: the final window ([metrics] final_window_s) is longer than "
        "the run";
  } else if (sr && ri) {
    auto ratio = [](const Metrics& m) { return *m.max_abs_error_final_m / m.max_abs_error_m; };
    c5.verdict = verdict(ratio(sr->metrics) <= 0.1 && ratio(ri->metrics) <= 0.1);
    c5.evidence = "max |z1| over the last 5 s / max |z1|: SRISE " + num(ratio(sr->metrics)) + " (" +
                  mm(*sr->metrics.max_abs_error_final_m) + "), RISE " + num(ratio(ri->metrics)) +
                  " (" + mm(*ri->metrics.max_abs_error_final_m) + ")";
  } else {
    c5.evidence = "needs both SRISE and RISE runs";
  }
  return c5;
}

ClaimVerdict claim5b(const std::optional<TheoryReport>& theory) {
  ClaimVerdict c5b = claim("5b", "Theorem 1's conditions hold for the SRISE gains",
                           "Lambda of (20) positive definite and beta >= (17)'s bound");
  if (theory && theory->lambda && theory->beta) {
    c5b.verdict = verdict(theory->theorem1_conditions_hold);
    c5b.evidence = "lambda_min(Lambda) = " + num(theory->lambda->lambda_min) +
                   "; beta = " + num(theory->beta->beta) +
                   " vs (17) beta_min = " + num(theory->beta->beta_min);
  } else {
    c5b.evidence = "no theory check given";
  }
  return c5b;
}

}  // namespace

std::vector<ClaimVerdict> evaluate_claims(const Scenario& s,
                                          const std::vector<SimulationResult>& runs,
                                          const std::optional<TheoryReport>& theory) {
  const SimulationResult* sr = find(runs, "srise");
  const SimulationResult* ri = find(runs, "rise");
  return {claim1(sr, s.simulation.u_sat_V),
          claim2(s, ri),
          claim3(sr, ri),
          claim4(s, sr, ri),
          claim5a(sr, ri),
          claim5b(theory)};
}

}  // namespace hyservo

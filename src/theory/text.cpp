// `hyservo check`'s text: the theory report, item by item, with the equation numbers.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "hyservo/theory/theory.hpp"

namespace hyservo {

namespace {

// The report's text, a printf-formatted line at a time.
struct Writer {
  std::ostringstream os;
  char buf[512];
  template <class... Args>
  void line(const char* fmt, Args... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    os << buf;
  }
};

// Items 1 and 2: the design model and the bound (13).
void write_model_and_bound(Writer& w, const TheoryReport& r) {
  w.line("scenario %s\n", r.scenario.c_str());
  w.line(
      "1. theta_n = [%.6g, %.6g, %.6g] (V s^3/m, V s/m, V s^2/m); omega_h = %.6g rad/s; "
      "design model: omega_n = %.6g rad/s, zeta = %.4g\n",
      r.theta_nominal.theta1, r.theta_nominal.theta2, r.theta_nominal.theta3,
      r.hydraulic_natural_frequency_rad_per_s, r.modes.natural_frequency_rad_per_s,
      r.modes.damping_ratio);
  const auto& b = r.bound13.bound;
  w.line(
      "2. bound (13): %.4g (jerk) + %.4g (velocity) + %.4g (acceleration) + gamma1 %.4g = "
      "u_bar %.6g V vs u_sat %.4g V: %s\n",
      b.jerk_term_V, b.velocity_term_V, b.acceleration_term_V, b.gamma1_V, b.u_bar_V,
      r.bound13.u_sat_V, r.bound13.holds ? "holds" : "FAILS");
  if (!r.bound13.holds) {
    if (r.bound13.largest_gamma1_V) {
      w.line("   the largest gamma1 satisfying (13) is %.6g V\n", *r.bound13.largest_gamma1_V);
    } else {
      w.line(
          "   no gamma1 > 0 satisfies (13) for this trajectory (sum of suprema %.6g V >= u_sat)\n",
          b.sum_of_suprema_V);
    }
  }
}

// Items 3 and 4: Λ (20) with c1..c5 (15), and β's condition (17).
void write_lambda_and_beta(Writer& w, const TheoryReport& r) {
  if (r.coefficients && r.lambda) {
    const auto& c = *r.coefficients;
    w.line("3. c1..c5 (15, derived) = %.6g, %.6g, %.6g, %.6g, %.6g\n", c.c1, c.c2, c.c3, c.c4,
           c.c5);
    const auto& e = r.lambda->eigenvalues;
    w.line("   eig(Lambda (20)) = %.6g, %.6g, %.6g, %.6g, %.6g; lambda_min = %.6g: %s\n", e[0],
           e[1], e[2], e[3], e[4], r.lambda->lambda_min,
           r.lambda->positive_definite ? "positive definite" : "NOT positive definite");
  }
  if (r.beta) {
    const auto& be = *r.beta;
    w.line(
        "4. sigma1 = %.6g V/s, sigma2 = %.6g V/s^2 (Delta reconstructed along an SRISE run); "
        "beta_min (17) = %.6g vs beta = %.6g: %s\n",
        be.sigma1_V_per_s, be.sigma2_V_per_s2, be.beta_min, be.beta, be.holds ? "holds" : "FAILS");
    if (be.largest_jump_V > 0) {
      w.line(
          "   Delta jumps by %.6g V at a disturbance window's end (f' jumps): Assumption 3 holds "
          "only piecewise\n",
          be.largest_jump_V);
    }
  }
}

// Items 5 and 6: the identity (22), and Λ's analytic bounds with the search that checks them.
void write_identity_and_bounds(Writer& w, const TheoryReport& r) {
  if (r.identity) {
    w.os << "5. identity (22): rms residual / rms rhs =";
    for (std::size_t i = 0; i < r.identity->periods_s.size(); ++i) {
      w.line(" %.3g (T=%.2g s)", r.identity->relative_residual[i], r.identity->periods_s[i]);
    }
    if (!r.identity->applicable) {
      w.os << ": NOT APPLICABLE (the projection of tanh v or tanh z_f is active in more than half "
              "of the periods, outside the paper's analysis)\n";
    } else {
      w.os << (r.identity->converges ? ": converges (derived c1..c5 confirmed)\n"
                                     : ": DOES NOT converge\n");
    }
  }
  if (r.bounds) {
    const auto& lb = *r.bounds;
    w.line("6. Lambda (20) needs g = gamma1*kr1 > %.4g (minor (1,5))", lb.g_lower);
    if (!lb.upper_applies) {
      w.os << "; no upper cap proven (a < 0): undecided analytically\n";
    } else {
      w.line(" and g < %.4g (minors (3,4), (4,5)): %s\n", lb.g_upper,
             lb.no_positive_definite
                 ? "NO gamma1, kr1, kr2 > 0 makes Lambda positive definite for this k1,k2,k3"
                 : "the interval is open (necessary only: the search decides)");
    }
  }
  if (r.search) {
    const auto& g = *r.search;
    if (g.found) {
      w.line(
          "   search: Lambda positive definite for this k1,k2,k3: e.g. kr1 = %.4g, kr2 = %.4g, "
          "gamma1 = "
          "%.4g (lambda_min %.4g)\n",
          g.kr1, g.kr2, g.gamma1, g.lambda_min);
    } else {
      w.line(
          "   search (cross-check): no kr1 in [%.0e, %.0e], kr2 in [%.0e, %.0e], gamma1 within "
          "(13) makes Lambda "
          "positive definite for this k1,k2,k3 (best lambda_min %.4g at kr1 = %.4g, kr2 = %.4g)\n",
          g.kr1_min, g.kr1_max, g.kr2_min, g.kr2_max, g.lambda_min, g.kr1, g.kr2);
    }
  }
}

// Item 7: the linearised loops' margins.
void write_loops(Writer& w, const TheoryReport& r) {
  if (!r.loops.empty()) {
    w.os
        << "7. linearised loops, broken at the valve input (closed form; hyservo freqresp measures "
           "them):\n";
  }
  for (const LoopCheck& l : r.loops) {
    const LoopMargins& m = l.margins;
    std::string gm = "GM none (the phase does not cross -180 deg)";
    std::string pm = "PM none (|L| does not cross 1)";
    if (std::isfinite(m.gain_margin_dB)) {
      std::snprintf(w.buf, sizeof w.buf, "GM %.4g dB at %.4g Hz", m.gain_margin_dB,
                    m.phase_crossover_Hz);
      gm = w.buf;
    }
    if (std::isfinite(m.phase_margin_deg)) {
      std::snprintf(w.buf, sizeof w.buf, "PM %.4g deg at %.4g Hz", m.phase_margin_deg,
                    m.gain_crossover_Hz);
      pm = w.buf;
    }
    w.line("   %-8s %s, %s, Ms %.4g, bandwidth %.4g Hz; %s%s%s\n", l.controller.c_str(), gm.c_str(),
           pm.c_str(), m.peak_sensitivity, m.bandwidth_Hz,
           l.spectral_radius < 1.0 ? "stable" : "UNSTABLE", l.left_out.empty() ? "" : "; without ",
           l.left_out.c_str());
  }
}

}  // namespace

std::string theory_text(const TheoryReport& r) {
  Writer w;
  write_model_and_bound(w, r);
  write_lambda_and_beta(w, r);
  write_identity_and_bounds(w, r);
  w.line("Theorem 1's conditions (Lambda PD and (17)): %s\n",
         r.theorem1_conditions_hold ? "hold" : "do NOT hold");
  write_loops(w, r);
  return w.os.str();
}

}  // namespace hyservo

// The paper's Case 1 gains as printed (scenarios/paper-case1.toml), for the tests that build a
// controller without a scenario. The gain structs have no defaults of their own: every gain of
// SRISE, RISE, ARC and ADRC is required.
#pragma once

#include "hyservo/control/rise.hpp"
#include "hyservo/control/srise.hpp"

namespace hyservo::test {

inline SriseGains paper_srise_gains() {
  SriseGains g;
  g.k1 = 50.0;
  g.k2 = 100.0;
  g.k3 = 50.0;
  g.kr1 = 20.0;
  g.kr2 = 10.0;
  g.beta = 0.05;
  g.gamma1 = 0.7;
  return g;
}

/// RISE (24) with "the same as the corresponding parameters of SRISE".
inline RiseGains paper_rise_gains() {
  RiseGains g;
  g.k1 = 50.0;
  g.k2 = 100.0;
  g.k3 = 50.0;
  g.kr1 = 20.0;
  g.beta = 0.05;
  return g;
}

}  // namespace hyservo::test

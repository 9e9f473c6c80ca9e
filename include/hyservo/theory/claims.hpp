// The paper's claims (Section V; docs/paper-reproduction.md, the claims) turned into checks with
// stated thresholds, evaluated on the runs of one scenario. Each verdict carries the numbers behind
// it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/theory.hpp"

namespace hyservo {

enum class Verdict { holds, fails, not_evaluated };
const char* verdict_name(Verdict v) noexcept;

struct ClaimVerdict {
  std::string id;         ///< as in docs/paper-reproduction.md, the claims: "1" … "5a", "5b"
  std::string claim;      ///< the paper's statement, shortened
  std::string criterion;  ///< how we decide it, with its thresholds
  Verdict verdict = Verdict::not_evaluated;
  std::string evidence;  ///< the numbers behind the verdict
};

/// Claims 1–5 from the SRISE and RISE runs of a scenario (a claim that needs a run that is
/// missing is not evaluated); 5b needs `theory` (check_theory()).
/// The criteria:
///  1. SRISE: max |u_cmd| ≤ u_sat over the whole run.
///  2. RISE: |u_cmd| > u_sat somewhere in the disturbance window (+0.5 s) and nowhere before it.
///  3. SRISE max |z1| and rms z1 both at most half of RISE's ("significantly": a factor 2).
///  4. SRISE's max |z1| in the window at most 2× its max before the window ("no fluctuations"),
///     while RISE's exceeds 2× its own.
///  5a. The runs: max |z1| over the last 5 s at most 10 % of the run's max |z1|, both controllers
///      (the error decays, as asymptotic tracking implies).
///  5b. Theorem 1's conditions for SRISE's gains: Λ positive definite and (17) (needs `theory`).
std::vector<ClaimVerdict> evaluate_claims(const Scenario& scenario,
                                          const std::vector<SimulationResult>& runs,
                                          const std::optional<TheoryReport>& theory);

}  // namespace hyservo

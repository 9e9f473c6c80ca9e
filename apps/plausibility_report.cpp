// The scenario's plausibility warnings on stderr, or with --strict as errors.
#include <iostream>

#include "hyservo/scenario/plausibility.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {

bool report_plausibility(const char* command, const Scenario& s, bool strict,
                         const std::string& where) {
  const std::vector<PlausibilityWarning> warnings = plausibility_warnings(s);
  for (const PlausibilityWarning& w : warnings) {
    std::cerr << "hyservo " << command << ": " << (strict ? "error" : "warning") << ": " << where
              << w.text() << "\n";
  }
  if (strict && !warnings.empty()) {
    std::cerr << "hyservo " << command << ": --strict: " << warnings.size()
              << " plausibility warning(s) refused; without --strict they are warnings only\n";
    return false;
  }
  return true;
}

}  // namespace hyservo::cli

// libFuzzer target: a Monte Carlo shard's partial result (partial-I-of-N.json) read three ways —
// as a whole document (rows_from_partial), while its text is parsed (read_partial) and while it
// is streamed (read_partial of a stream, what `hyservo merge` does with a file) — gives the same
// rows or the same message. Bytes that are not JSON are refused by
// both; anything else (different outcomes, another exception, a crash, a sanitizer report, a
// hang) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

#include "hyservo/studies/montecarlo.hpp"

namespace {

// The whole document parsed first: a number it cannot hold (1e400) is JSON that is not a partial,
// which read_partial reports as it reports any other malformed partial.
hyservo::MonteCarloRows read_whole(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    throw;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("fuzz.json: malformed partial result: ") + e.what());
  }
  return hyservo::rows_from_partial(j, "fuzz.json");
}

enum class Reading { whole, text, stream };

hyservo::MonteCarloRows read(std::string_view text, Reading how) {
  if (how == Reading::whole) return read_whole(text);
  if (how == Reading::text) return hyservo::read_partial(text, "fuzz.json");
  std::istringstream in{std::string(text)};
  return hyservo::read_partial(in, "fuzz.json");
}

std::string outcome(std::string_view text, Reading how) {
  try {
    return "rows " + hyservo::partial_json(read(text, how)).dump();
  } catch (const nlohmann::json::parse_error&) {
    return "not JSON";
  } catch (const std::invalid_argument& e) {
    return std::string("refused: ") + e.what();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string whole = outcome(text, Reading::whole);
  if (whole != outcome(text, Reading::text) || whole != outcome(text, Reading::stream)) {
    std::abort();
  }
  return 0;
}

// The merge of Monte Carlo shards' partial results (partial.cpp reads them) into the
// rows one whole run gives, and the re-derivation of every draw.
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "hyservo/studies/montecarlo.hpp"
#include "run.hpp"

namespace hyservo {

using nlohmann::json;

namespace {

// The study's identity: the header without the scenario's path (the digest identifies the
// scenario text and its overrides, however the path was spelled).
json identity(json header) {
  header.erase("source");
  return header;
}

// Which part draws each sample (-1: none), after checking that every part is of the first's
// study and that no sample is drawn twice or beyond the study. A table of every sample, unless
// the header (read from a file) claims more samples than the parts draw: then some are missing
// for sure, and a map of the drawn ones finds which without allocating for the claim (a sample
// count of 10^15); that case throws.
std::vector<int> owners_of_samples(const std::vector<MonteCarloRows>& parts,
                                   const std::vector<std::string>& sources) {
  const MonteCarloRows& first = parts.front();
  const long samples = first.header.at("samples").get<long>();
  std::size_t drawn = 0;
  for (const MonteCarloRows& part : parts) drawn += part.draws.size();
  const auto claimed = static_cast<std::size_t>(samples);
  const bool sparse = claimed > drawn;
  std::vector<int> seen(sparse ? 0 : claimed, -1);
  std::unordered_map<std::uint64_t, int> seen_sparse;
  auto owner_of = [&](std::uint64_t k) -> int& {
    return sparse ? seen_sparse.try_emplace(k, -1).first->second : seen[k];
  };
  const json expected = identity(first.header);
  for (std::size_t p = 0; p < parts.size(); ++p) {
    if (identity(parts[p].header) != expected) {
      std::string differ;
      for (const auto& [k, v] : expected.items()) {
        if (parts[p].header.value(k, json()) != v) differ += (differ.empty() ? "" : ", ") + k;
      }
      throw std::invalid_argument("merge: " + sources[p] + " belongs to another study than " +
                                  sources[0] + " (" + (differ.empty() ? "fields" : differ) +
                                  " differ)");
    }
    for (const SampleDraw& d : parts[p].draws) {
      if (d.index >= static_cast<std::uint64_t>(samples)) {
        throw std::invalid_argument("merge: " + sources[p] + " has sample " +
                                    std::to_string(d.index) + ", beyond the study's " +
                                    std::to_string(samples));
      }
      int& owner = owner_of(d.index);
      if (owner >= 0) {
        throw std::invalid_argument("merge: sample " + std::to_string(d.index) + " is in both " +
                                    sources[static_cast<std::size_t>(owner)] + " and " +
                                    sources[p]);
      }
      owner = static_cast<int>(p);
    }
  }
  // Every drawn index is below the claim and drawn once (checked above), so samples are missing
  // exactly when the claim exceeds the draws: claimed − drawn of them.
  if (sparse) {
    const std::size_t missing = claimed - drawn;
    std::string list;  // the first five
    for (std::uint64_t k = 0, listed = 0; listed < std::min<std::size_t>(missing, 5); ++k) {
      if (seen_sparse.contains(k)) continue;
      list += (listed++ ? ", " : "") + std::to_string(k);
    }
    throw std::invalid_argument(
        "merge: " + std::to_string(missing) + " of " + std::to_string(samples) +
        " samples are in no partial (first: " + list + "); a shard is missing");
  }
  return seen;
}

// Each run by (sample, controller of the header's list): slot sample · C + c, 8 bytes a run (a
// map keyed by sample and name took ≈ 15 times that). A run on a controller the study does not
// list is checked for duplicates and left out of the merge, as before.
std::vector<SampleRun*> runs_by_slot(std::vector<MonteCarloRows>& parts,
                                     const std::vector<std::string>& sources,
                                     const std::vector<int>& owner,
                                     const std::vector<std::string>& controllers) {
  std::vector<SampleRun*> slots(owner.size() * controllers.size(), nullptr);
  std::set<std::pair<std::uint64_t, std::string>> unlisted;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (SampleRun& r : parts[p].runs) {
      if (r.sample >= owner.size() || owner[r.sample] != static_cast<int>(p)) {
        throw std::invalid_argument("merge: " + sources[p] + " has a run on sample " +
                                    std::to_string(r.sample) + ", which it does not draw");
      }
      const auto c = std::find(controllers.begin(), controllers.end(), r.controller);
      const bool twice =
          c == controllers.end()
              ? !unlisted.emplace(r.sample, r.controller).second
              : std::exchange(slots[r.sample * controllers.size() +
                                    static_cast<std::size_t>(c - controllers.begin())],
                              &r) != nullptr;
      if (twice) {
        throw std::invalid_argument("merge: " + sources[p] + " has the run of " + r.controller +
                                    " on sample " + std::to_string(r.sample) + " twice");
      }
    }
  }
  return slots;
}

}  // namespace

MonteCarloRows merge_partials(std::vector<MonteCarloRows>&& parts,
                              const std::vector<std::string>& sources) {
  if (parts.empty()) throw std::invalid_argument("merge: no partial results given");
  const std::vector<int> owner = owners_of_samples(parts, sources);
  const auto controllers = parts.front().header.at("controllers").get<std::vector<std::string>>();
  const std::vector<SampleRun*> slots = runs_by_slot(parts, sources, owner, controllers);
  for (std::uint64_t k = 0; k < owner.size(); ++k) {
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      if (slots[k * controllers.size() + c] == nullptr) {
        throw std::invalid_argument("merge: no run of controller " + controllers[c] +
                                    " on sample " + std::to_string(k));
      }
    }
  }
  std::vector<SampleDraw*> draws(owner.size());
  for (auto& part : parts) {
    for (SampleDraw& d : part.draws) draws[d.index] = &d;
  }
  // Rows in sample order, exactly as one whole run lays them out, moved out of the parts; a part
  // whose rows are all moved is released (shards are consecutive ranges of samples, so the
  // memory held is the parts' plus about one part's, not twice the study's).
  std::vector<std::size_t> left(parts.size());
  for (std::size_t p = 0; p < parts.size(); ++p) left[p] = parts[p].draws.size();
  MonteCarloRows out;
  out.header = parts.front().header;
  out.shard = Shard{1, 1};
  out.draws.reserve(draws.size());
  out.runs.reserve(slots.size());
  for (std::uint64_t k = 0; k < draws.size(); ++k) {
    out.draws.push_back(*draws[k]);  // trivially copyable
    for (std::size_t c = 0; c < controllers.size(); ++c)
      out.runs.push_back(std::move(*slots[k * controllers.size() + c]));
    const auto p = static_cast<std::size_t>(owner[k]);
    if (--left[p] == 0) parts[p] = MonteCarloRows{};
  }
  parts.clear();
  return out;
}

MonteCarloRows merge_partials(const std::vector<MonteCarloRows>& parts,
                              const std::vector<std::string>& sources) {
  return merge_partials(std::vector<MonteCarloRows>(parts), sources);
}

void verify_draws(const MonteCarloRows& rows, const Scenario& scenario, const std::string& source) {
  const std::uint64_t digest = rows.header.at("digest").get<std::uint64_t>();
  if (scenario.digest != digest) {
    throw std::invalid_argument("merge: " + source +
                                " is not the study's scenario (its digest differs from the "
                                "partials'); give the file the study was run on");
  }
  const std::uint64_t seed = rows.header.at("seed").get<std::uint64_t>();
  for (const SampleDraw& d : rows.draws) {
    const json recorded = detail::draw_json(d);
    const json derived = detail::draw_json(draw_sample(scenario, seed, d.index));
    if (recorded == derived) continue;
    // Name the first field that differs (a plant parameter by its key).
    std::string field;
    for (const auto& [k, v] : derived.items()) {
      if (recorded.at(k) == v) continue;
      field = k;
      for (const auto& [kk, vv] : v.items()) {
        if (v.is_object() && recorded.at(k).value(kk, json()) != vv) {
          field.append(".").append(kk);
          break;
        }
      }
      break;
    }
    throw std::invalid_argument("merge: sample " + std::to_string(d.index) +
                                ": the recorded draw differs from the one (" + source + ", seed " +
                                std::to_string(seed) + ", index) gives, in " +
                                (field.empty() ? std::string("its fields") : field) +
                                ": a partial was edited or made by another build");
  }
}

}  // namespace hyservo

// The merge of Monte Carlo shards' partial results (montecarlo_partial.cpp reads them) into the
// rows one whole run gives, and the re-derivation of every draw.
#include <cmath>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "hyservo/montecarlo.hpp"
#include "montecarlo_run.hpp"

namespace hyservo {

using nlohmann::json;

namespace {

// The study's identity: the header without the scenario's path (the digest identifies the
// scenario text and its overrides, however the path was spelled).
json identity(json header) {
  header.erase("source");
  return header;
}

}  // namespace

MonteCarloRows merge_partials(const std::vector<MonteCarloRows>& parts,
                              const std::vector<std::string>& sources) {
  if (parts.empty()) throw std::invalid_argument("merge: no partial results given");
  const MonteCarloRows& first = parts.front();
  const long samples = first.header.at("samples").get<long>();
  // Which part draws each sample: a table of every sample, unless the header (read from a file)
  // claims more samples than the parts draw, when some are missing for sure and a map of the
  // drawn ones finds which without allocating for the claim (a sample count of 10^15).
  std::size_t drawn = 0;
  for (const MonteCarloRows& part : parts) drawn += part.draws.size();
  const auto claimed = static_cast<std::size_t>(samples);
  const bool sparse = claimed > drawn;
  std::vector<int> seen(sparse ? 0 : claimed, -1);
  std::unordered_map<std::uint64_t, int> seen_sparse;
  auto owner_of = [&](std::uint64_t k) -> int& {
    return sparse ? seen_sparse.try_emplace(k, -1).first->second : seen[k];
  };
  MonteCarloRows out;
  out.header = first.header;
  out.shard = Shard{1, 1};
  std::vector<std::pair<std::uint64_t, std::size_t>> order;  // (first sample, part)
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const json expected = identity(first.header);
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
    order.emplace_back(parts[p].draws.empty() ? 0 : parts[p].draws.front().index, p);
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
  // Rows in sample order, exactly as one whole run lays them out.
  std::vector<const SampleDraw*> draws(seen.size());
  for (const auto& part : parts) {
    for (const SampleDraw& d : part.draws) draws[d.index] = &d;
  }
  const auto controllers = first.header.at("controllers").get<std::vector<std::string>>();
  std::map<std::pair<std::uint64_t, std::string>, const SampleRun*> runs;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (const SampleRun& r : parts[p].runs) {
      if (r.sample >= seen.size() || seen[r.sample] != static_cast<int>(p)) {
        throw std::invalid_argument("merge: " + sources[p] + " has a run on sample " +
                                    std::to_string(r.sample) + ", which it does not draw");
      }
      if (!runs.emplace(std::make_pair(r.sample, r.controller), &r).second) {
        throw std::invalid_argument("merge: " + sources[p] + " has the run of " + r.controller +
                                    " on sample " + std::to_string(r.sample) + " twice");
      }
    }
  }
  out.draws.reserve(draws.size());
  out.runs.reserve(draws.size() * controllers.size());
  for (const SampleDraw* d : draws) {
    out.draws.push_back(*d);
    for (const std::string& c : controllers) {
      const auto it = runs.find({d->index, c});
      if (it == runs.end()) {
        throw std::invalid_argument("merge: no run of controller " + c + " on sample " +
                                    std::to_string(d->index));
      }
      out.runs.push_back(*it->second);
    }
  }
  return out;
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

#include "hyservo/engine/metrics.hpp"

#include <type_traits>

namespace hyservo {

std::optional<double> metric_value(const Metrics& m, const MetricInfo& info) noexcept {
  return std::visit(
      [&](auto member) -> std::optional<double> {
        using T = std::remove_cvref_t<decltype(m.*member)>;
        if constexpr (std::is_same_v<T, std::optional<double>>) {
          return m.*member;
        } else {
          return static_cast<double>(m.*member);
        }
      },
      info.member);
}

const MetricInfo* find_metric(std::string_view name) noexcept {
  for (const MetricInfo& m : kMetrics) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace hyservo

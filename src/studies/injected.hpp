// A controller with a known signal added to its command, which the period loop then limits and
// applies: the frequency response's sine (frequency_response.cpp) and the excitation of a
// closed-loop identification experiment (identify_log.cpp). The signal is a disturbance the
// controller does not know: the input it measures as applied is its own command after the limit,
// not the valve's (which holds the signal).
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>

#include "hyservo/control/controller.hpp"

namespace hyservo::detail {

class Injected final : public Controller {
 public:
  /// w[k] is added at period k (nothing after its end); `inner` and `w` must outlive this.
  Injected(Controller& inner, std::span<const double> w, double u_sat_V)
      : inner_(inner), w_(w), u_sat_(u_sat_V) {}
  const char* name() const noexcept override { return inner_.name(); }
  void reset() noexcept override {
    inner_.reset();
    k_ = 0;
    own_applied_ = 0.0;
  }
  double step(const Measurement& y, const ReferenceSample& r) noexcept override {
    Measurement own = y;
    own.u_applied_V = own_applied_;
    const double c = inner_.step(own, r);
    own_applied_ = std::clamp(c, -u_sat_, u_sat_);
    const std::size_t k = k_++;
    return k < w_.size() ? c + w_[k] : c;
  }
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }

 private:
  Controller& inner_;
  std::span<const double> w_;
  double u_sat_;
  std::size_t k_ = 0;
  double own_applied_ = 0.0;
};

}  // namespace hyservo::detail

#include "hyservo/controller.hpp"

namespace hyservo {

double feedforward_V(const Theta& n, const ReferenceSample& r) noexcept {
  return n.theta1 * r.j_m_per_s3 + n.theta2 * r.v_m_per_s + n.theta3 * r.a_m_per_s2;
}

}  // namespace hyservo

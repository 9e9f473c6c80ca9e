#pragma once

namespace hyservo {
/// The library's version, "MAJOR.MINOR.PATCH".
inline constexpr const char* kVersion = "0.1.0";
}  // namespace hyservo

// A unit's SI base-unit exponents for FMI 2.0's <BaseUnit> (fmu.hpp: fmu_base_unit).
#include <array>
#include <charconv>
#include <string>
#include <string_view>

#include "hyservo/bindings/fmu.hpp"

namespace hyservo {
namespace {

// Exponents of kg, m, s, A, K, mol, cd, rad (FMI 2.0's BaseUnit attributes, in its order).
using Exponents = std::array<int, 8>;
constexpr std::array<const char*, 8> kBaseNames = {"kg", "m", "s", "A", "K", "mol", "cd", "rad"};

// The symbols hyservo's fields use, as base units.
bool symbol_exponents(std::string_view sym, Exponents& e) {
  struct Symbol {
    const char* name;
    Exponents exponents;
  };
  static constexpr Symbol kSymbols[] = {
      {"kg", {1, 0, 0, 0, 0, 0, 0, 0}},  {"m", {0, 1, 0, 0, 0, 0, 0, 0}},
      {"s", {0, 0, 1, 0, 0, 0, 0, 0}},   {"A", {0, 0, 0, 1, 0, 0, 0, 0}},
      {"K", {0, 0, 0, 0, 1, 0, 0, 0}},   {"rad", {0, 0, 0, 0, 0, 0, 0, 1}},
      {"N", {1, 1, -2, 0, 0, 0, 0, 0}},  {"Pa", {1, -1, -2, 0, 0, 0, 0, 0}},
      {"V", {1, 2, -3, -1, 0, 0, 0, 0}}, {"Hz", {0, 0, -1, 0, 0, 0, 0, 0}},
      {"W", {1, 2, -3, 0, 0, 0, 0, 0}},  {"J", {1, 2, -2, 0, 0, 0, 0, 0}}};
  for (const Symbol& s : kSymbols) {
    if (sym == s.name) {
      e = s.exponents;
      return true;
    }
  }
  return false;
}

// "a*b^2*c" into e with `sign` (+1 numerator, -1 denominator); false for anything else.
bool add_product(std::string_view p, int sign, Exponents& e) {
  if (p.size() >= 2 && p.front() == '(' && p.back() == ')') p = p.substr(1, p.size() - 2);
  if (p == "1") return true;
  while (!p.empty()) {
    const std::size_t star = p.find('*');
    std::string_view factor = p.substr(0, star);
    p = star == std::string_view::npos ? std::string_view() : p.substr(star + 1);
    int power = 1;
    if (const std::size_t caret = factor.find('^'); caret != std::string_view::npos) {
      const std::string_view digits = factor.substr(caret + 1);
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), power);
      if (ec != std::errc() || ptr != digits.data() + digits.size()) return false;
      factor = factor.substr(0, caret);
    }
    Exponents f{};
    if (!symbol_exponents(factor, f)) return false;
    for (std::size_t i = 0; i < e.size(); ++i) e[i] += sign * power * f[i];
  }
  return true;
}

}  // namespace

std::string fmu_base_unit(const std::string& unit) {
  std::string_view u = unit;
  Exponents e{};
  const std::size_t slash = u.find('/');
  if (!add_product(u.substr(0, slash), 1, e)) return "";
  if (slash != std::string_view::npos && !add_product(u.substr(slash + 1), -1, e)) return "";
  std::string out = "<BaseUnit";
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (e[i] != 0) out += std::string(" ") + kBaseNames[i] + "=\"" + std::to_string(e[i]) + "\"";
  }
  return out + "/>";
}

}  // namespace hyservo

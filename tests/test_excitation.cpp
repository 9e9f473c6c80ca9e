// The excitation signals of identification (studies/excitation.hpp): the LFSR's maximal period,
// each signal's amplitude and band, and bad options refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"

using namespace hyservo;

// Every order's register runs through all 2^n − 1 non-zero states before it repeats: a
// maximal-length sequence, with 2^(n−1) ones in a period.
TEST(Excitation, EveryLfsrOrderIsMaximalLength) {
  for (int order = 2; order <= 20; ++order) {
    const std::size_t period = (std::size_t{1} << order) - 1;
    const std::vector<std::uint8_t> bits = lfsr_bits(order, 1, 2 * period);
    std::size_t ones = 0;
    for (std::size_t i = 0; i < period; ++i) ones += bits[i];
    EXPECT_EQ(ones, period / 2 + 1) << order;
    EXPECT_TRUE(std::equal(bits.begin(), bits.begin() + static_cast<long>(period),
                           bits.begin() + static_cast<long>(period)))
        << order;
    // No shorter period: the window of `order` bits at i is the register, distinct for all i.
    std::vector<bool> seen(std::size_t{1} << order, false);
    for (std::size_t i = 0; i < period; ++i) {
      std::size_t w = 0;
      for (int b = 0; b < order; ++b)
        w = (w << 1) | bits[(i + static_cast<std::size_t>(b)) % period];
      EXPECT_FALSE(seen[w]) << order << " at " << i;
      seen[w] = true;
    }
  }
  EXPECT_THROW(lfsr_bits(25, 1, 10), std::invalid_argument);
}

TEST(Excitation, EachSignalStaysWithinItsAmplitudeAndBand) {
  ExcitationOptions o;
  o.amplitude_V = 0.1;
  o.duration_s = 2.0;
  const std::vector<double> prbs = excitation_signal(o, 2e-4);
  ASSERT_EQ(prbs.size(), 10001U);
  for (std::size_t k = 0; k < prbs.size(); ++k) {
    EXPECT_EQ(std::fabs(prbs[k]), 0.1);
    if (k % 4 != 0) {  // a bit every clock_periods = 4
      EXPECT_EQ(prbs[k], prbs[k - 1]) << k;
    }
  }
  for (const ExcitationKind kind : {ExcitationKind::multisine, ExcitationKind::chirp}) {
    o.kind = kind;
    o.from_Hz = 2.0;
    o.to_Hz = 100.0;
    const std::vector<double> u = excitation_signal(o, 2e-4);
    double peak = 0.0;
    for (const double v : u) peak = std::max(peak, std::fabs(v));
    EXPECT_LE(peak, 0.1 * (1 + 1e-12));
    EXPECT_GT(peak, 0.099);
  }
  // The chirp's phase: 2π f0 L (e^{t/L} − 1), so its instantaneous frequency is f0 at t = 0 and
  // to_Hz at the end; its zero crossings at t = 0 and where the phase is π.
  o.kind = ExcitationKind::chirp;
  EXPECT_EQ(excitation_signal(o, 2e-4).front(), 0.0);
}

TEST(Excitation, BadOptionsAreRefusedByName) {
  auto message = [](const ExcitationOptions& o, double period) {
    try {
      o.validate(period);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  ExcitationOptions o;
  o.amplitude_V = -1.0;
  EXPECT_NE(message(o, 2e-4).find("amplitude_V = -1"), std::string::npos) << message(o, 2e-4);
  o = {};
  o.kind = ExcitationKind::multisine;
  o.to_Hz = 3000.0;
  EXPECT_NE(message(o, 2e-4).find("Nyquist"), std::string::npos) << message(o, 2e-4);
  o.to_Hz = 0.5;
  EXPECT_NE(message(o, 2e-4).find("must be below to_Hz"), std::string::npos);
  o = {};
  o.duration_s = 1e-3;
  o.clock_periods = 100;
  EXPECT_NE(message(o, 2e-4).find("fewer than two bits"), std::string::npos);
  // 10^5 s at 5 kHz is 5·10^8 rows: `hyservo excite` held its CSV in memory until the kernel
  // killed it (23 GB). At most kMaxExcitationRows.
  o = {};
  o.duration_s = 1e5;
  EXPECT_NE(message(o, 2e-4).find("duration_s = 100000 s at the period 0.0002 s is more than "
                                  "2000000 rows (400 s)"),
            std::string::npos)
      << message(o, 2e-4);
  o.duration_s = 399.0;
  EXPECT_EQ(message(o, 2e-4), "");
}

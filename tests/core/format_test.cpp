// The number formatter of reports and captions: digits after the point, rounding, magnitudes beyond any
// fixed buffer, %g's compact form and zero-padded file names.
#include "tilam/core/format.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

namespace tilam {
namespace {

TEST(Format, FixedGivesTheRequestedDigitsRoundedToNearest) {
  EXPECT_EQ(formatFixed(0.12345, 3), "0.123");
  EXPECT_EQ(formatFixed(0.1236, 3), "0.124");
  EXPECT_EQ(formatFixed(2.0, 1), "2.0");
  EXPECT_EQ(formatFixed(-3.14159, 4), "-3.1416");
  EXPECT_EQ(formatFixed(80.44, 0), "80");
  EXPECT_EQ(formatFixed(0.00004, 4), "0.0000");
  EXPECT_EQ(formatFixed(12.5, 5), "12.50000");
}

TEST(Format, FixedWritesAnyMagnitudeWhole) {
  // 1e300 has 301 integer digits: longer than any small buffer, written whole.
  const std::string big = formatFixed(1e300, 2);
  ASSERT_EQ(big.size(), 301u + 3u);
  EXPECT_EQ(big.substr(0, 4), "1000");
  EXPECT_EQ(big.substr(big.size() - 3), ".00");
  EXPECT_EQ(formatFixed(-std::numeric_limits<double>::max(), 0).size(), 310u);  // '-' and 309 digits
}

TEST(Format, FixedNamesNonFiniteValues) {
  EXPECT_EQ(formatFixed(std::numeric_limits<double>::infinity(), 3), "inf");
  EXPECT_EQ(formatFixed(-std::numeric_limits<double>::infinity(), 3), "-inf");
  EXPECT_EQ(formatFixed(std::nan(""), 3), "nan");
}

TEST(Format, CompactDropsTrailingZerosAndSwitchesToExponents) {
  EXPECT_EQ(formatCompact(0.5), "0.5");
  EXPECT_EQ(formatCompact(2.0), "2");
  EXPECT_EQ(formatCompact(-0.25), "-0.25");
  EXPECT_EQ(formatCompact(1e-7), "1e-07");
  EXPECT_EQ(formatCompact(1234567.0), "1.23457e+06");
}

TEST(Format, ZeroPaddedFillsToTheWidthAndKeepsWiderValues) {
  EXPECT_EQ(formatZeroPadded(7, 3), "007");
  EXPECT_EQ(formatZeroPadded(0, 3), "000");
  EXPECT_EQ(formatZeroPadded(42, 6), "000042");
  EXPECT_EQ(formatZeroPadded(1234, 3), "1234");
  EXPECT_EQ(formatZeroPadded(-5, 3), "-05");
}

}  // namespace
}  // namespace tilam

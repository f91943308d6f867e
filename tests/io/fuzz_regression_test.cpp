// Regression tests of what fuzzing the readers found (tests/fuzz, packaging/fuzz.sh): each feeds the exact
// bytes of a finding, or its minimal form, and checks the clear error that replaced the crash.

#include <gtest/gtest.h>

#include <string>

#include "tilam/io/cloud_readers.h"
#include "tilam/io/pcd.h"

namespace tilam {
namespace {

// An ascii PCD whose POINTS (2^62) no data can hold: the decoder reserved POINTS values per column and threw
// std::length_error (with POINTS 10^9 it allocated 8 GB per column and died of memory under the fuzzer).
TEST(FuzzRegression, AsciiPcdWithAbsurdPointsIsATruncationError) {
  const std::string text =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4611686018427387904\nHEIGHT 1\n"
      "POINTS 4611686018427387904\nDATA ascii\n1 2 3\n";
  const std::string expected =
      "huge.pcd: truncated: ascii data has 1 point line(s) after the header (line 8), POINTS says 4611686018427387904";
  auto scan = parseScanPcd(text, "huge.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(), expected);
  auto cloud = parsePointCloud(text, "huge.pcd", CloudFormat::Pcd);
  ASSERT_FALSE(cloud);
  EXPECT_EQ(cloud.message(), expected);
}

}  // namespace
}  // namespace tilam

#include "tilam/io/pcd.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "io_test_util.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

using test::expectSameScan;
using test::freshDir;

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "in: " << (text)

// A PCL-style header for the given field lines, POINTS n and DATA encoding.
std::string header(const std::string& fields, const std::string& size, const std::string& type, std::size_t n,
                   const std::string& data) {
  std::string count;
  for (std::size_t i = 0, k = 0; i < fields.size(); ++i)
    if (i == 0 || fields[i] == ' ') count += (k++ == 0 ? "1" : " 1");
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " +
         type + "\nCOUNT " + count + "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(n) + "\nDATA " + data + "\n";
}

std::string encoded(const Scan& scan) {
  auto bytes = encodeScanPcd(scan);
  EXPECT_TRUE(bytes) << bytes.message();
  return bytes ? *bytes : std::string();
}

TEST(PcdHeader, ParsesAPclStyleBinaryHeader) {
  const std::string text = header("x y z intensity", "4 4 4 4", "F F F F", 3, "binary") + std::string(48, '\0');
  auto h = parsePcdHeader(text, "a.pcd");
  ASSERT_TRUE(h) << h.message();
  ASSERT_EQ(h->fields.size(), 4u);
  EXPECT_EQ(h->fields[3].name, "intensity");
  EXPECT_EQ(h->points, 3u);
  EXPECT_EQ(h->pointSize(), 16u);
  EXPECT_EQ(h->encoding, PcdEncoding::Binary);
  EXPECT_EQ(h->data_offset, text.size() - 48);
  EXPECT_EQ(h->findField("z"), std::optional<std::size_t>(2));
}

TEST(PcdHeader, SizeWithFewerValuesThanFieldsNamesLine) {
  const std::string text = header("x y z intensity", "4 4 4", "F F F F", 1, "ascii") + "1 2 3 4\n";
  auto h = parsePcdHeader(text, "scans/001.pcd");
  ASSERT_FALSE(h);
  EXPECT_EQ(h.message(), "scans/001.pcd:4: SIZE has 3 value(s), FIELDS (line 3) has 4");
}

TEST(PcdHeader, PointsDifferentFromWidthTimesHeightNamesLine) {
  std::string text = header("x y z", "4 4 4", "F F F", 10, "binary") + std::string(120, '\0');
  text.replace(text.find("HEIGHT 1"), 8, "HEIGHT 2");
  auto h = parsePcdHeader(text, "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_EQ(h.message(), "c.pcd:10: POINTS 10 but WIDTH 10 x HEIGHT 2 = 20");
}

TEST(PcdHeader, UnknownKeyNamesLine) {
  std::string text = header("x y z", "4 4 4", "F F F", 0, "binary");
  text.insert(text.find("WIDTH"), "COLOUR red\n");
  auto h = parsePcdHeader(text, "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_HAS(h.message(), "c.pcd:7: unknown PCD header key 'COLOUR'");
}

TEST(PcdHeader, UnsupportedTypeSizeNamesField) {
  auto h = parsePcdHeader(header("x y z", "4 2 4", "F F F", 0, "binary"), "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_HAS(h.message(), "c.pcd:5: field 'y': TYPE F with SIZE 2 is not supported");
}

TEST(PcdHeader, MissingRequiredKeyIsNamed) {
  std::string text = header("x y z", "4 4 4", "F F F", 0, "binary");
  text.erase(text.find("POINTS"), std::string("POINTS 0\n").size());
  auto h = parsePcdHeader(text, "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_EQ(h.message(), "c.pcd: the PCD header has no POINTS line");
}

TEST(PcdHeader, BinaryGarbageIsNotAPcdFile) {
  const std::string garbage("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16);
  auto h = parsePcdHeader(garbage, "image.pcd");
  ASSERT_FALSE(h);
  EXPECT_HAS(h.message(), "image.pcd:1: unknown PCD header key '?PNG'");
}

TEST(PcdHeader, HeaderWithoutDataLineIsTruncated) {
  std::string text = header("x y z", "4 4 4", "F F F", 0, "binary");
  text.resize(text.find("POINTS"));
  auto h = parsePcdHeader(text, "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_HAS(h.message(), "c.pcd: not a PCD file or truncated header: no DATA line");
}

TEST(PcdHeader, TruncatedBinaryDataNamesByteOffsetAndSizes) {
  const std::string head = header("x y z", "4 4 4", "F F F", 100, "binary");
  auto h = parsePcdHeader(head + std::string(1199, '\0'), "scans/003.pcd");
  ASSERT_FALSE(h);
  EXPECT_EQ(h.message(), "scans/003.pcd: truncated: binary data needs 1200 bytes after the header at byte " +
                             std::to_string(head.size()) + ", the file has " + std::to_string(head.size() + 1199) +
                             " bytes");
}

TEST(PcdHeader, HugePointCountDoesNotOverflow) {
  std::string text = header("x y z", "8 8 8", "F F F", 1, "binary");
  const std::string big = "2305843009213693952";  // 2^61: POINTS * 24 overflows 64 bits
  text.replace(text.find("WIDTH 1"), 7, "WIDTH " + big);
  text.replace(text.find("POINTS 1"), 8, "POINTS " + big);
  auto h = parsePcdHeader(text, "c.pcd");
  ASSERT_FALSE(h);
  EXPECT_HAS(h.message(), "overflows");
}

TEST(Pcd, RawScanWithLabelsRoundTripsExactly) {
  std::mt19937 rng(1);
  const Scan scan = test::makeRawScan(rng, 200, ScanAngleConvention::PaperText, /*labels=*/true);
  auto back = parseScanPcd(encoded(scan), "s.pcd", ScanAngleConvention::PaperText);
  ASSERT_TRUE(back) << back.message();
  expectSameScan(scan, *back);
}

TEST(Pcd, WrittenHeaderListsTheDocumentedFields) {
  std::mt19937 rng(2);
  const std::string bytes = encoded(test::makeRawScan(rng, 5, ScanAngleConvention::PaperEquations, true));
  EXPECT_HAS(bytes,
             "FIELDS x y z intensity range beam turntable line true_ground\nSIZE 4 4 4 4 4 4 4 4 1\n"
             "TYPE F F F F F F F I U\nCOUNT 1 1 1 1 1 1 1 1 1\nWIDTH 5\nHEIGHT 1\n");
  EXPECT_HAS(bytes, "POINTS 5\nDATA binary\n");
}

TEST(Pcd, CloudOnlyScanRoundTripsWithoutRaw) {
  std::mt19937 rng(3);
  const Scan scan = test::makeCloudScan(rng, 40, /*labels=*/false);
  const std::string bytes = encoded(scan);
  EXPECT_HAS(bytes, "FIELDS x y z\n");
  auto back = parseScanPcd(bytes, "s.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(back) << back.message();
  expectSameScan(scan, *back);
}

TEST(Pcd, EmptyScanRoundTrips) {
  auto back = parseScanPcd(encoded(Scan{}), "empty.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(back) << back.message();
  EXPECT_TRUE(back->cloud_L.empty());
  EXPECT_TRUE(back->raw.measurements.empty());
}

TEST(Pcd, SameScanGivesSameBytes) {
  std::mt19937 a(4), b(4);
  EXPECT_EQ(encoded(test::makeRawScan(a, 50, ScanAngleConvention::PaperText, true)),
            encoded(test::makeRawScan(b, 50, ScanAngleConvention::PaperText, true)));
}

TEST(Pcd, UnknownLabelIsStoredAs255AndReadBack) {
  Scan scan;
  scan.cloud_L.points = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6), Eigen::Vector3d(7, 8, 9)};
  scan.cloud_L.label = {PointLabel::Ground, PointLabel::NonGround, PointLabel::Unknown};
  const std::string bytes = encoded(scan);
  ASSERT_GE(bytes.size(), 13u * 3);
  const std::size_t data = bytes.size() - 13 * 3;  // x y z true_ground: 13 bytes per point
  EXPECT_EQ(static_cast<unsigned char>(bytes[data + 12]), 1);
  EXPECT_EQ(static_cast<unsigned char>(bytes[data + 13 + 12]), 0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[data + 26 + 12]), 255);
  auto back = parseScanPcd(bytes, "s.pcd", ScanAngleConvention::PaperText);
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(back->cloud_L.label, scan.cloud_L.label);
}

TEST(Pcd, RawOnlyScanGetsPointsFromEquations) {
  std::mt19937 rng(5);
  Scan scan = test::makeRawScan(rng, 10, ScanAngleConvention::PaperEquations, false);
  const PointCloud expected = laserPointsFromRaw(scan.raw);
  scan.cloud_L = PointCloud{};
  EXPECT_EQ(scanPointCount(scan), 10u);
  auto back = parseScanPcd(encoded(scan), "s.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->cloud_L.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(back->cloud_L.points[i], test::floatExact(expected.points[i]));
  EXPECT_EQ(back->cloud_L.line, expected.line);
}

TEST(Pcd, ReadsAsciiWithCommentsExtraFieldsAndAnyFieldOrder) {
  const std::string text =
      "# written by hand\nVERSION .7\nFIELDS rgb z y x line intensity\nSIZE 4 8 4 4 2 1\nTYPE F F F F U U\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n"
      "4.2108e+06 3.5 2 1 7 200\n\n0 -0.25 1e-3 -4 65535 0\n";
  auto scan = parseScanPcd(text, "hand.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(scan) << scan.message();
  ASSERT_EQ(scan->cloud_L.size(), 2u);
  EXPECT_EQ(scan->cloud_L.points[0], Eigen::Vector3d(1, 2, 3.5));
  EXPECT_EQ(scan->cloud_L.points[1], Eigen::Vector3d(-4, 1e-3, -0.25));
  EXPECT_EQ(scan->cloud_L.line, (std::vector<std::int32_t>{7, 65535}));
  EXPECT_EQ(scan->cloud_L.intensity, (std::vector<float>{200.0f, 0.0f}));
  EXPECT_FALSE(scan->cloud_L.hasLabel());
  EXPECT_TRUE(scan->raw.measurements.empty());
}

TEST(Pcd, AsciiWithBadNumberNamesLineAndField) {
  const std::string text = header("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\n1 2.5x 3\n";
  auto scan = parseScanPcd(text, "bad.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(), "bad.pcd:13: point 1: field 'y': expected a value of type F4, found '2.5x'");
}

TEST(Pcd, AsciiIntegerOutOfRangeForItsTypeIsAnError) {
  const std::string text = header("x y z line", "4 4 4 1", "F F F U", 1, "ascii") + "1 2 3 256\n";
  auto scan = parseScanPcd(text, "bad.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_HAS(scan.message(), "bad.pcd:12: point 0: field 'line': expected a value of type U1, found '256'");
}

TEST(Pcd, AsciiWithWrongValueCountNamesLine) {
  const std::string text = header("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\n1 2\n";
  auto scan = parseScanPcd(text, "bad.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(), "bad.pcd:13: point 1: expected 3 values, found 2");
}

TEST(Pcd, TruncatedAsciiSaysHowManyPointsItFound) {
  const std::string text = header("x y z", "4 4 4", "F F F", 3, "ascii") + "1 2 3\n4 5 6\n";
  auto scan = parseScanPcd(text, "cut.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(),
            "cut.pcd: truncated: ascii data has 2 point line(s) after the header (line 11), POINTS says 3");
}

TEST(Pcd, AsciiNanPointIsRejectedNamingLineAndIndex) {
  const std::string text = header("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\nnan 2 3\n";
  auto scan = parseScanPcd(text, "nan.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_HAS(scan.message(), "nan.pcd:13: point 1: x is nan; session scans must not contain non-finite values");
}

TEST(Pcd, BinaryInfPointIsRejectedNamingByteOffsetAndIndex) {
  Scan scan;
  scan.cloud_L.points = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6)};
  std::string bytes = encoded(scan);
  const float inf = std::numeric_limits<float>::infinity();
  const std::size_t z1 = bytes.size() - 4;  // point 1, z
  std::memcpy(&bytes[z1], &inf, 4);
  auto back = parseScanPcd(bytes, "inf.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(), "inf.pcd: byte " + std::to_string(z1) +
                                ": point 1: z is inf; session scans must not contain non-finite values");
}

TEST(Pcd, LabelOtherThanGroundNonGroundUnknownIsAnError) {
  const std::string text = header("x y z true_ground", "4 4 4 1", "F F F U", 1, "ascii") + "1 2 3 7\n";
  auto scan = parseScanPcd(text, "l.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_HAS(scan.message(), "l.pcd:12: point 0: true_ground is 7, expected 1 (ground), 0 (not ground) or 255");
}

TEST(Pcd, SignedLabelMinusOneIsUnknown) {
  const std::string text = header("x y z true_ground", "4 4 4 1", "F F F I", 2, "ascii") + "1 2 3 -1\n1 2 3 1\n";
  auto scan = parseScanPcd(text, "l.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(scan) << scan.message();
  EXPECT_EQ(scan->cloud_L.label, (std::vector<PointLabel>{PointLabel::Unknown, PointLabel::Ground}));
}

TEST(Pcd, MissingCoordinateFieldIsNamed) {
  const std::string text = header("x y intensity", "4 4 4", "F F F", 0, "ascii");
  auto scan = parseScanPcd(text, "xy.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_EQ(scan.message(), "xy.pcd: no field 'z' (FIELDS: x y intensity); a scan needs x y z");
}

TEST(Pcd, PartialRawFieldsAreRejected) {
  const std::string text = header("x y z range beam", "4 4 4 4 4", "F F F F F", 0, "ascii");
  auto scan = parseScanPcd(text, "raw.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_HAS(scan.message(), "raw.pcd: raw measurements need all of the fields range, beam, turntable and line");
}

TEST(Pcd, FloatLineFieldIsRejected) {
  const std::string text = header("x y z line", "4 4 4 4", "F F F F", 0, "ascii");
  auto scan = parseScanPcd(text, "line.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_HAS(scan.message(), "field 'line' has TYPE F, expected an integer type");
}

TEST(Pcd, EncodeRejectsRawOfADifferentSize) {
  std::mt19937 rng(6);
  Scan scan = test::makeRawScan(rng, 10, ScanAngleConvention::PaperEquations, false);
  scan.raw.measurements.pop_back();
  auto bytes = encodeScanPcd(scan);
  ASSERT_FALSE(bytes);
  EXPECT_EQ(bytes.message(), "scan: 9 raw measurements for 10 points; the PCD stores one raw measurement per point");
}

TEST(Pcd, EncodeRejectsNonFinitePointNamingIndex) {
  Scan scan;
  scan.cloud_L.points = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, std::nan(""), 0)};
  auto bytes = encodeScanPcd(scan);
  ASSERT_FALSE(bytes);
  EXPECT_HAS(bytes.message(), "point 1");
}

TEST(Pcd, EncodeRejectsValuesBeyondFloatRange) {
  Scan scan;
  scan.cloud_L.points = {Eigen::Vector3d(1e300, 0, 0)};
  auto bytes = encodeScanPcd(scan);
  ASSERT_FALSE(bytes);
  EXPECT_HAS(bytes.message(), "scan: point 0: x");
}

TEST(Pcd, EncodeRejectsCloudAndRawLinesThatDisagree) {
  std::mt19937 rng(7);
  Scan scan = test::makeRawScan(rng, 10, ScanAngleConvention::PaperEquations, false);
  scan.cloud_L.line[4] += 1;
  auto bytes = encodeScanPcd(scan);
  ASSERT_FALSE(bytes);
  EXPECT_HAS(bytes.message(), "scan: point 4: cloud line");
}

TEST(Pcd, WriteAndReadFileRoundTrip) {
  const auto dir = freshDir();
  std::mt19937 rng(8);
  const Scan scan = test::makeRawScan(rng, 64, ScanAngleConvention::PaperText, true);
  ASSERT_TRUE(writeScanPcd(dir / "scan.pcd", scan));
  auto back = readScanPcd(dir / "scan.pcd", ScanAngleConvention::PaperText);
  ASSERT_TRUE(back) << back.message();
  expectSameScan(scan, *back);
}

TEST(Pcd, TruncatedFileOnDiskNamesFileAndOffset) {
  const auto dir = freshDir();
  std::mt19937 rng(9);
  ASSERT_TRUE(writeScanPcd(dir / "003.pcd", test::makeRawScan(rng, 64, ScanAngleConvention::PaperText, true)));
  const std::string full = test::readText(dir / "003.pcd");
  test::writeText(dir / "003.pcd", full.substr(0, full.size() - 100));
  auto back = readScanPcd(dir / "003.pcd", ScanAngleConvention::PaperText);
  ASSERT_FALSE(back);
  const std::size_t header_size = full.size() - 64 * 33;
  EXPECT_EQ(back.message(), (dir / "003.pcd").string() + ": truncated: binary data needs " + std::to_string(64 * 33) +
                                " bytes after the header at byte " + std::to_string(header_size) + ", the file has " +
                                std::to_string(full.size() - 100) + " bytes");
}

TEST(Pcd, MissingFileNamesPath) {
  const auto dir = freshDir();
  auto back = readScanPcd(dir / "nope.pcd", ScanAngleConvention::PaperText);
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(), (dir / "nope.pcd").string() + ": cannot open: No such file or directory");
}

}  // namespace
}  // namespace tilam

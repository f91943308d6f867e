#include "tilam/io/csv_logs.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "io_test_util.h"

namespace tilam {
namespace {

using test::freshDir;
using test::readText;
using test::writeText;

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "in: " << (text)

// Reads a CSV of any of the four kinds and returns only the status (for the bad-input cases).
using Reader = Status (*)(const std::filesystem::path&);
struct Kind {
  const char* name;
  const char* header;
  const char* row;  // a valid row with t = 1 (the second value is replaced in the NaN cases)
  Reader read;
};

const Kind kKinds[] = {
    {"imu", "t,roll,pitch,yaw,wx,wy,wz", "1,0.1,0.2,0.3,0.01,0.02,0.03",
     [](const std::filesystem::path& p) { return readImuCsv(p).status(); }},
    {"odom", "t,v", "1,0.1", [](const std::filesystem::path& p) { return readOdometryCsv(p).status(); }},
    {"ground_truth", "t,x,y,z,yaw,pitch,roll", "1,1,2,3,0.1,0.2,0.3",
     [](const std::filesystem::path& p) { return readGroundTruthCsv(p).status(); }},
    {"markers", "t,x,y,z", "1,1,2,3", [](const std::filesystem::path& p) { return readMarkersCsv(p).status(); }},
};

class CsvBadInput : public ::testing::TestWithParam<Kind> {
 protected:
  // Writes header, a valid row at t = 0.5, then `third_line` (the file's line 3); returns the read status.
  Status readWithThirdLine(const std::string& third_line) {
    path_ = freshDir() / (std::string(GetParam().name) + ".csv");
    std::string second = GetParam().row;
    second.replace(0, 1, "0.5");
    writeText(path_, std::string(GetParam().header) + "\n" + second + "\n" + third_line + "\n");
    return GetParam().read(path_);
  }
  // The valid row with its second value replaced by `value`.
  std::string rowWith(const std::string& value) const {
    std::string row = GetParam().row;
    const std::size_t a = row.find(',') + 1;
    const std::size_t b = row.find(',', a);
    return row.replace(a, (b == std::string::npos ? row.size() : b) - a, value);
  }
  std::string at(std::size_t line) const { return path_.string() + ":" + std::to_string(line) + ": "; }
  std::filesystem::path path_;
};

TEST_P(CsvBadInput, ValidFileReads) {
  const Status s = readWithThirdLine(GetParam().row);
  EXPECT_TRUE(s) << s.message();
}

TEST_P(CsvBadInput, NanRowNamesFileLineAndColumn) {
  const Status s = readWithThirdLine(rowWith("nan"));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3) + "column '");
  EXPECT_HAS(s.message(), "': expected a finite number, found 'nan'");
}

TEST_P(CsvBadInput, InfRowNamesFileAndLine) {
  const Status s = readWithThirdLine(rowWith("-inf"));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3));
  EXPECT_HAS(s.message(), "expected a finite number, found '-inf'");
}

TEST_P(CsvBadInput, PartlyNumericFieldIsRejected) {
  const Status s = readWithThirdLine(rowWith("0.5m"));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3));
  EXPECT_HAS(s.message(), "expected a number, found '0.5m'");
}

TEST_P(CsvBadInput, EmptyFieldIsRejected) {
  const Status s = readWithThirdLine(rowWith(""));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3));
  EXPECT_HAS(s.message(), "expected a number, found ''");
}

TEST_P(CsvBadInput, UnsortedTimestampsNameLineAndBothTimes) {
  std::string row = GetParam().row;
  row.replace(0, 1, "0.25");
  const Status s = readWithThirdLine(row);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), at(3) + "t 0.25 is not after t 0.5 on line 2; times must increase strictly");
}

TEST_P(CsvBadInput, RepeatedTimestampIsRejected) {
  std::string row = GetParam().row;
  row.replace(0, 1, "0.5");
  const Status s = readWithThirdLine(row);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3) + "t 0.5 is not after t 0.5");
}

TEST_P(CsvBadInput, WrongColumnCountNamesLine) {
  const Status s = readWithThirdLine(std::string(GetParam().row) + ",7");
  ASSERT_FALSE(s);
  const std::string header = GetParam().header;
  const std::size_t width = static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  EXPECT_EQ(s.message(), at(3) + "expected " + std::to_string(width) + " comma-separated values (" + GetParam().header +
                             "), found " + std::to_string(width + 1));
}

TEST_P(CsvBadInput, WrongHeaderNamesLineOne) {
  path_ = freshDir() / "x.csv";
  writeText(path_, std::string(GetParam().header) + ",extra\n" + GetParam().row + "\n");
  const Status s = GetParam().read(path_);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(1) + "expected the header '" + GetParam().header + "'");
}

TEST_P(CsvBadInput, BlankLineInTheMiddleIsRejected) {
  const Status s = readWithThirdLine(std::string("\n") + GetParam().row);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(3) + "empty line");
}

TEST_P(CsvBadInput, TrailingBlankLinesAndCrLfAreAccepted) {
  path_ = freshDir() / "x.csv";
  writeText(path_, std::string(GetParam().header) + "\r\n" + GetParam().row + "\r\n\n\n");
  const Status s = GetParam().read(path_);
  EXPECT_TRUE(s) << s.message();
}

TEST_P(CsvBadInput, MissingFileNamesPath) {
  path_ = freshDir() / "missing.csv";
  const Status s = GetParam().read(path_);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), path_.string() + ": cannot open: No such file or directory");
}

TEST_P(CsvBadInput, EmptyFileSaysHeaderExpected) {
  path_ = freshDir() / "empty.csv";
  writeText(path_, "");
  const Status s = GetParam().read(path_);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), at(1) + "empty file, expected the header");
}

INSTANTIATE_TEST_SUITE_P(AllLogs, CsvBadInput, ::testing::ValuesIn(kKinds),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_P(CsvBadInput, OnlyAnUnterminatedLastLineMayBeATornWrite) {
  // A recorder killed inside a write(2) leaves the last line cut and without its line end: every such cut of the
  // last row that is not a whole row is dropped; the same cut with a line end, or anywhere but last, is an error.
  const std::string row = GetParam().row;
  std::string second = row;
  second.replace(0, 1, "0.5");
  const std::string head = std::string(GetParam().header) + "\n" + second + "\n";
  path_ = freshDir() / "torn.csv";
  for (std::size_t cut = 1; cut < row.size(); ++cut) {
    const std::string torn = row.substr(0, cut);
    if (std::count(torn.begin(), torn.end(), ',') == std::count(row.begin(), row.end(), ',')) continue;  // parses
    writeText(path_, head + torn);
    const Status dropped = GetParam().read(path_);
    EXPECT_TRUE(dropped) << "cut " << cut << ": " << dropped.message();
    writeText(path_, head + torn + "\n");
    EXPECT_FALSE(GetParam().read(path_)) << "cut " << cut;
    writeText(path_, head + torn + "\n" + row);
    EXPECT_FALSE(GetParam().read(path_)) << "cut " << cut;
  }
}

TEST(CsvLogs, ATornLastRowIsDroppedAndAWholeUnterminatedOneKept) {
  const std::filesystem::path p = freshDir() / "imu.csv";
  const std::string head = "t,roll,pitch,yaw,wx,wy,wz\n0.5,0.1,0.2,0.3,0.01,0.02,0.03\n";
  writeText(p, head + "1,0.1,0.2,0.3,0.01");
  Result<std::vector<ImuSample>> torn = readImuCsv(p);
  ASSERT_TRUE(torn) << torn.message();
  EXPECT_EQ(torn->size(), 1U);
  writeText(p, head + "1,0.1,0.2,0.3,0.01,0.02,0.03");
  Result<std::vector<ImuSample>> whole = readImuCsv(p);
  ASSERT_TRUE(whole) << whole.message();
  ASSERT_EQ(whole->size(), 2U);
  EXPECT_EQ(whole->back().rate_B_rad_s.z(), 0.03);
}

TEST(CsvLogs, ImuRoundTripIsExact) {
  const auto dir = freshDir();
  const Session s = test::makeSession(21);
  ASSERT_TRUE(writeImuCsv(dir / "imu.csv", s.imu));
  auto back = readImuCsv(dir / "imu.csv");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), s.imu.size());
  for (std::size_t i = 0; i < s.imu.size(); ++i) {
    EXPECT_EQ((*back)[i].t_s, s.imu[i].t_s);
    EXPECT_EQ((*back)[i].attitude.yaw_rad, s.imu[i].attitude.yaw_rad);
    EXPECT_EQ((*back)[i].attitude.pitch_rad, s.imu[i].attitude.pitch_rad);
    EXPECT_EQ((*back)[i].attitude.roll_rad, s.imu[i].attitude.roll_rad);
    EXPECT_EQ((*back)[i].rate_B_rad_s, s.imu[i].rate_B_rad_s);
  }
}

TEST(CsvLogs, ImuColumnsAreRollPitchYawInThatOrder) {
  const auto dir = freshDir();
  writeText(dir / "imu.csv", "t,roll,pitch,yaw,wx,wy,wz\n0,1,2,3,4,5,6\n");
  auto imu = readImuCsv(dir / "imu.csv");
  ASSERT_TRUE(imu) << imu.message();
  EXPECT_EQ((*imu)[0].attitude.roll_rad, 1.0);
  EXPECT_EQ((*imu)[0].attitude.pitch_rad, 2.0);
  EXPECT_EQ((*imu)[0].attitude.yaw_rad, 3.0);
  EXPECT_EQ((*imu)[0].rate_B_rad_s, Eigen::Vector3d(4, 5, 6));
}

TEST(CsvLogs, OdometryIsWrittenInShortestExactForm) {
  const auto dir = freshDir();
  ASSERT_TRUE(writeOdometryCsv(dir / "odom.csv", {{0.1, 0.25}, {1e-5 + 1, -0.0}, {1e21, 1.0 / 3.0}}));
  EXPECT_EQ(readText(dir / "odom.csv"), "t,v\n0.1,0.25\n1.00001,-0\n1e+21,0.3333333333333333\n");
  auto back = readOdometryCsv(dir / "odom.csv");
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ((*back)[2].speed_m_s, 1.0 / 3.0);
  EXPECT_EQ((*back)[1].t_s, 1e-5 + 1);
}

TEST(CsvLogs, SameSamplesGiveSameBytes) {
  const auto dir = freshDir();
  const Session s = test::makeSession(22);
  ASSERT_TRUE(writeMarkersCsv(dir / "a.csv", s.markers));
  ASSERT_TRUE(writeMarkersCsv(dir / "b.csv", test::makeSession(22).markers));
  EXPECT_EQ(readText(dir / "a.csv"), readText(dir / "b.csv"));
}

TEST(CsvLogs, MarkersRoundTripIsExact) {
  const auto dir = freshDir();
  const Session s = test::makeSession(23);
  ASSERT_TRUE(writeMarkersCsv(dir / "markers.csv", s.markers));
  auto back = readMarkersCsv(dir / "markers.csv");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), s.markers.size());
  for (std::size_t i = 0; i < s.markers.size(); ++i) {
    EXPECT_EQ((*back)[i].t_s, s.markers[i].t_s);
    EXPECT_EQ((*back)[i].position_W, s.markers[i].position_W);
  }
}

TEST(CsvLogs, GroundTruthRoundTripKeepsTimesAndTranslationsExactly) {
  const auto dir = freshDir();
  const Session s = test::makeSession(24);
  ASSERT_TRUE(writeGroundTruthCsv(dir / "ground_truth.csv", s.ground_truth));
  auto back = readGroundTruthCsv(dir / "ground_truth.csv");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), s.ground_truth.size());
  for (std::size_t i = 0; i < s.ground_truth.size(); ++i) {
    EXPECT_EQ((*back)[i].t_s, s.ground_truth[i].t_s);
    EXPECT_EQ((*back)[i].T_W_B.translation(), s.ground_truth[i].T_W_B.translation());
    EXPECT_TRUE((*back)[i].T_W_B.linear().isApprox(s.ground_truth[i].T_W_B.linear(), 1e-14)) << i;
  }
}

TEST(CsvLogs, GroundTruthAnglesAreYawPitchRollOfTheDocumentedConvention) {
  const auto dir = freshDir();
  writeText(dir / "gt.csv", "t,x,y,z,yaw,pitch,roll\n2,1,2,3,0.5,-0.2,0.1\n");
  auto gt = readGroundTruthCsv(dir / "gt.csv");
  ASSERT_TRUE(gt) << gt.message();
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_TRUE((*gt)[0].T_W_B.linear().isApprox(expected, 1e-15));
  EXPECT_EQ((*gt)[0].T_W_B.translation(), Eigen::Vector3d(1, 2, 3));
}

TEST(CsvLogs, WriterRefusesNonFiniteValues) {
  const auto dir = freshDir();
  std::vector<ImuSample> imu(2);
  imu[1].t_s = 1.0;
  imu[1].rate_B_rad_s.y() = std::nan("");
  const Status s = writeImuCsv(dir / "imu.csv", imu);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), (dir / "imu.csv").string() + ": sample 1: wy is not finite");
  EXPECT_FALSE(std::filesystem::exists(dir / "imu.csv"));
}

TEST(CsvLogs, WriterRefusesUnsortedTimes) {
  const auto dir = freshDir();
  const Status s = writeOdometryCsv(dir / "odom.csv", {{1.0, 0.1}, {0.5, 0.1}});
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), "sample 1: t 0.5 is not after t 1");
}

TEST(CsvLogs, EmptyLogHasOnlyTheHeader) {
  const auto dir = freshDir();
  ASSERT_TRUE(writeOdometryCsv(dir / "odom.csv", {}));
  EXPECT_EQ(readText(dir / "odom.csv"), "t,v\n");
  auto back = readOdometryCsv(dir / "odom.csv");
  ASSERT_TRUE(back) << back.message();
  EXPECT_TRUE(back->empty());
}

}  // namespace
}  // namespace tilam

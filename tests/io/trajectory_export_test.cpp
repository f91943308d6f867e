// Trajectory export: each format read back (TUM with our reader, KITTI and CSV with small parsers here) against
// the poses written, the format names, and errors that leave existing files alone.

#include "tilam/io/trajectory_export.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io_test_util.h"
#include "tilam/core/rotation.h"
#include "tilam/io/tum.h"

namespace tilam {
namespace {

using test::freshDir;
using test::listDir;
using test::readText;
using test::writeText;

// The fixture's ground truth (arbitrary yaw, pitch and roll) and a pose at pitch -89 deg, near gimbal lock.
Trajectory trajectory() {
  Trajectory t = test::makeSession(31).ground_truth;
  StampedPose steep;
  steep.t_s = t.back().t_s + 0.125;
  steep.T_W_B = makeTransform(Eigen::Vector3d(-3.25, 1e-7, 123.5), EulerZYX{2.5, -89.0 * M_PI / 180.0, -0.3});
  t.push_back(steep);
  return t;
}

// Each line's numbers, split at `separator`; strtod reads shortest round-trip text back exactly.
std::vector<std::vector<double>> parseRows(const std::string& text, char separator) {
  std::vector<std::vector<double>> rows;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<double> row;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, separator);) {
      char* end = nullptr;
      row.push_back(std::strtod(field.c_str(), &end));
      EXPECT_EQ(*end, '\0') << "not a number: '" << field << "' in line '" << line << "'";
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(TrajectoryExport, FormatsFromExtensionsAndNames) {
  EXPECT_EQ(trajectoryFormatFromPath("a/b.tum"), TrajectoryFormat::Tum);
  EXPECT_EQ(trajectoryFormatFromPath("b.KITTI"), TrajectoryFormat::Kitti);
  EXPECT_EQ(trajectoryFormatFromPath("b.Csv"), TrajectoryFormat::Csv);
  EXPECT_EQ(trajectoryFormatFromPath("b.txt"), std::nullopt);  // TUM or KITTI: ambiguous
  EXPECT_EQ(trajectoryFormatFromPath("tum"), std::nullopt);
  for (TrajectoryFormat f : {TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Csv})
    EXPECT_EQ(trajectoryFormatFromString(toString(f)), f);
  EXPECT_EQ(toString(TrajectoryFormat::Kitti), "kitti");
  EXPECT_EQ(trajectoryFormatFromString("TUM"), std::nullopt);
}

TEST(TrajectoryExport, TumIsWhatWriteTumWritesAndReadsBack) {
  const auto dir = freshDir();
  const Trajectory t = trajectory();
  ASSERT_TRUE(writeTrajectory(dir / "t.tum", t, TrajectoryFormat::Tum));
  const auto tum = encodeTum(t);
  ASSERT_TRUE(tum) << tum.message();
  EXPECT_EQ(readText(dir / "t.tum"), *tum);
  const auto back = readTum(dir / "t.tum");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ((*back)[i].t_s, t[i].t_s) << i;
    EXPECT_EQ((*back)[i].T_W_B.translation(), t[i].T_W_B.translation()) << i;
    EXPECT_TRUE((*back)[i].T_W_B.linear().isApprox(t[i].T_W_B.linear(), 1e-14)) << i;
  }
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"t.tum"});
}

TEST(TrajectoryExport, KittiLinesAreTheRowMajorTopOfTheMatrixExactly) {
  const auto dir = freshDir();
  const Trajectory t = trajectory();
  ASSERT_TRUE(writeTrajectory(dir / "t.kitti", t, TrajectoryFormat::Kitti));
  const std::string text = readText(dir / "t.kitti");
  const auto rows = parseRows(text, ' ');
  ASSERT_EQ(rows.size(), t.size()) << "no header, one line per pose";
  for (std::size_t k = 0; k < t.size(); ++k) {
    ASSERT_EQ(rows[k].size(), 12u) << k;
    const Eigen::Matrix4d m = t[k].T_W_B.matrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_EQ(rows[k][static_cast<std::size_t>(4 * r + c)], m(r, c)) << k;
  }
}

TEST(TrajectoryExport, CsvAnglesRebuildTheRotationInTheProjectConvention) {
  const auto dir = freshDir();
  const Trajectory t = trajectory();
  ASSERT_TRUE(writeTrajectory(dir / "t.csv", t, TrajectoryFormat::Csv));
  const std::string text = readText(dir / "t.csv");
  const std::size_t header_end = text.find('\n');
  ASSERT_NE(header_end, std::string::npos);
  EXPECT_EQ(text.substr(0, header_end), "t_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg");
  const auto rows = parseRows(text.substr(header_end + 1), ',');
  ASSERT_EQ(rows.size(), t.size());
  constexpr double kDegToRad = M_PI / 180.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::vector<double>& v = rows[k];
    ASSERT_EQ(v.size(), 7u) << k;
    EXPECT_EQ(v[0], t[k].t_s) << k;
    EXPECT_EQ(Eigen::Vector3d(v[1], v[2], v[3]), t[k].T_W_B.translation()) << k;
    // R_W_B = Rz(yaw) Ry(pitch) Rx(roll), with the written roll, pitch, yaw.
    const Eigen::Matrix3d R = rotationFromEuler(EulerZYX{v[6] * kDegToRad, v[5] * kDegToRad, v[4] * kDegToRad});
    EXPECT_TRUE(R.isApprox(t[k].T_W_B.linear(), 1e-12)) << k << "\n" << R << "\n" << t[k].T_W_B.linear();
  }
  // The steep pose: pitch -89 deg (nose up), within [-90, 90].
  EXPECT_NEAR(rows.back()[5], -89.0, 1e-9);
}

TEST(TrajectoryExport, EmptyTrajectoryIsAnErrorNamingThePathAndWritesNothing) {
  const auto dir = freshDir();
  for (TrajectoryFormat f : {TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Csv}) {
    const auto path = dir / (std::string("t.") + std::string(toString(f)));
    const Status s = writeTrajectory(path, {}, f);
    ASSERT_FALSE(s) << toString(f);
    EXPECT_EQ(s.message(), path.string() + ": the trajectory is empty, nothing to export");
  }
  EXPECT_TRUE(listDir(dir).empty());
}

TEST(TrajectoryExport, NonFiniteValuesAndUnsortedTimesNameThePoseAndColumn) {
  Trajectory t = trajectory();
  t[2].T_W_B.translation().y() = std::numeric_limits<double>::quiet_NaN();
  const auto kitti = encodeTrajectory(t, TrajectoryFormat::Kitti);
  ASSERT_FALSE(kitti);
  EXPECT_EQ(kitti.message(), "pose 2: ty is not finite");
  const auto csv = encodeTrajectory(t, TrajectoryFormat::Csv);
  ASSERT_FALSE(csv);
  EXPECT_EQ(csv.message(), "pose 2: y_m is not finite");
  const auto tum = encodeTrajectory(t, TrajectoryFormat::Tum);
  ASSERT_FALSE(tum);
  EXPECT_EQ(tum.message(), "pose 2: ty is not finite");

  Trajectory unsorted = trajectory();
  unsorted[4].t_s = unsorted[3].t_s;
  for (TrajectoryFormat f : {TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Csv}) {
    const auto r = encodeTrajectory(unsorted, f);
    ASSERT_FALSE(r) << toString(f);
    EXPECT_EQ(r.message(), "pose 4: time is not after the pose before; times must increase strictly");
  }
}

TEST(TrajectoryExport, FailedWriteLeavesTheExistingFileIntact) {
  const auto dir = freshDir();
  writeText(dir / "t.csv", "old");
  Trajectory bad = trajectory();
  bad[0].t_s = std::numeric_limits<double>::infinity();
  const Status s = writeTrajectory(dir / "t.csv", bad, TrajectoryFormat::Csv);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.message(), (dir / "t.csv").string() + ": pose 0: t_s is not finite");
  EXPECT_EQ(readText(dir / "t.csv"), "old");
  EXPECT_EQ(listDir(dir), std::vector<std::string>{"t.csv"});  // no temp file left

  const Status no_dir = writeTrajectory(dir / "missing" / "t.tum", trajectory(), TrajectoryFormat::Tum);
  ASSERT_FALSE(no_dir);
  EXPECT_EQ(no_dir.message().rfind((dir / "missing" / "t.tum").string() + ": ", 0), 0u) << no_dir.message();
  EXPECT_NE(no_dir.message().find("No such file or directory"), std::string::npos) << no_dir.message();

  // The target is a directory: the rename fails, the directory and its content stay.
  std::filesystem::create_directory(dir / "d.kitti");
  writeText(dir / "d.kitti" / "keep", "keep");
  ASSERT_FALSE(writeTrajectory(dir / "d.kitti", trajectory(), TrajectoryFormat::Kitti));
  EXPECT_EQ(readText(dir / "d.kitti" / "keep"), "keep");
  EXPECT_EQ(listDir(dir), (std::vector<std::string>{"d.kitti", "t.csv"}));
}

}  // namespace
}  // namespace tilam

#include "tilam/io/tum.h"

#include <gtest/gtest.h>

#include "io_test_util.h"

namespace tilam {
namespace {

using test::freshDir;
using test::writeText;

TEST(Tum, RoundTripKeepsTimesAndTranslationsExactly) {
  const auto dir = freshDir();
  const Trajectory trajectory = test::makeSession(31).ground_truth;
  ASSERT_TRUE(writeTum(dir / "traj.txt", trajectory));
  auto back = readTum(dir / "traj.txt");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), trajectory.size());
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    EXPECT_EQ((*back)[i].t_s, trajectory[i].t_s);
    EXPECT_EQ((*back)[i].T_W_B.translation(), trajectory[i].T_W_B.translation());
    EXPECT_TRUE((*back)[i].T_W_B.linear().isApprox(trajectory[i].T_W_B.linear(), 1e-14)) << i;
  }
}

TEST(Tum, WritesHeaderAndQuaternionWithNonNegativeW) {
  const auto dir = freshDir();
  StampedPose pose;
  pose.t_s = 1.5;
  pose.T_W_B = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(writeTum(dir / "t.txt", {pose}));
  const std::string text = test::readText(dir / "t.txt");
  EXPECT_EQ(text.substr(0, text.find('\n')), "# timestamp tx ty tz qx qy qz qw");
  auto back = readTum(dir / "t.txt");
  ASSERT_TRUE(back) << back.message();
  EXPECT_TRUE((*back)[0].T_W_B.isApprox(pose.T_W_B, 1e-15));
  EXPECT_GE(Eigen::Quaterniond((*back)[0].T_W_B.linear()).w(), 0.0);
}

TEST(Tum, SkipsCommentsAndBlankLinesAndAcceptsTabs) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "# evo export\n\n0.0 0 0 0 0 0 0 1\n# mid comment\n1.0\t1 2 3\t0 0 0 1\n");
  auto back = readTum(dir / "t.txt");
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[1].T_W_B.translation(), Eigen::Vector3d(1, 2, 3));
}

TEST(Tum, QuaternionIsNormalisedOnRead) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "0 0 0 0 0 0 2 2\n");  // 90 deg about z, scaled by 2 * sqrt(2)
  auto back = readTum(dir / "t.txt");
  ASSERT_TRUE(back) << back.message();
  const Eigen::Matrix3d R = (*back)[0].T_W_B.linear();
  EXPECT_TRUE((R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-15));
  EXPECT_TRUE(R.isApprox(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-15));
}

TEST(Tum, ZeroQuaternionIsRejectedNamingLine) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "# c\n0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 0\n");
  auto back = readTum(dir / "t.txt");
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(),
            (dir / "t.txt").string() + ":3: the quaternion (qx qy qz qw) has length 0, cannot normalise it");
}

TEST(Tum, WrongValueCountNamesLine) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n");
  auto back = readTum(dir / "t.txt");
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(),
            (dir / "t.txt").string() + ":2: expected 8 values (timestamp tx ty tz qx qy qz qw), found 7");
}

TEST(Tum, NonNumberNamesLineAndColumn) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n");
  auto back = readTum(dir / "t.txt");
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(), (dir / "t.txt").string() + ":2: tz: expected a number, found 'zero'");
}

TEST(Tum, UnsortedTimesNameLineAndBothTimes) {
  const auto dir = freshDir();
  writeText(dir / "t.txt", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n");
  auto back = readTum(dir / "t.txt");
  ASSERT_FALSE(back);
  EXPECT_EQ(back.message(),
            (dir / "t.txt").string() + ":2: timestamp 1 is not after 2 on line 1; times must increase strictly");
}

}  // namespace
}  // namespace tilam

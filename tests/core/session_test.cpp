#include "tilam/core/session.h"

#include <gtest/gtest.h>

namespace tilam {
namespace {

SessionManifest twoScans() {
  SessionManifest m;
  m.scans = {{0, 0.0, 9.6, "scans/000.pcd", 10}, {1, 70.0, 9.6, "scans/001.pcd", 12}};
  return m;
}

TEST(SessionManifest, DefaultsAreValid) { EXPECT_TRUE(SessionManifest().validate()); }

TEST(SessionManifest, WrongFormatVersionSaysBothVersions) {
  SessionManifest m = twoScans();
  m.format_version = 7;
  const Status s = m.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("7"), std::string::npos);
  EXPECT_NE(s.message().find(std::to_string(kSessionFormatVersion)), std::string::npos);
}

TEST(SessionManifest, OverlappingScansAreRejected) {
  SessionManifest m = twoScans();
  m.scans[1].t_s = 5.0;
  const Status s = m.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("scans[1]"), std::string::npos);
}

TEST(SessionManifest, ScanFileOutsideTheSessionIsRejected) {
  SessionManifest m = twoScans();
  m.scans[0].file = "../elsewhere.pcd";
  EXPECT_FALSE(m.validate());
  m.scans[0].file = "/etc/passwd";
  EXPECT_FALSE(m.validate());
}

TEST(SessionManifest, NamesTheBadSensorField) {
  SessionManifest m = twoScans();
  m.laser.beam_max_deg = m.laser.beam_min_deg - 1.0;
  const Status s = m.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("laser.beam_max_deg"), std::string::npos);
}

TEST(RobotGeometry, RejectsReflectionInMount) {
  RobotGeometry g;
  g.T_B_L.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();
  const Status s = g.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("T_B_L"), std::string::npos);
}

}  // namespace
}  // namespace tilam

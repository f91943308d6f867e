// The terrain-inclination models (core/terrain) on simulated LMS200 turntable scans, against the simulator's own
// contact model (poseOnTerrain on the soil the wheels ride on) along the next 6 m of the planned path. The
// laser sees the grass on top of the soil (+-2 cm, 0.1-0.5 m wavelengths) with range noise, and the far ground
// comes in rings metres apart: this is what the defaults are for.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/robot_on_terrain.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/drivers/sim/world_generator.h"

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Errors {
  double rms_angle = 0.0, max_angle = 0.0, max_z = 0.0;
  int samples = 0;
};

// The ground points (true labels) of a scan taken at arc length s0 (0 or 6 m) of the simulator's default path, and the
// model errors against poseOnTerrain every 5 cm from s0 to s0 + 6 m.
class TerrainOnSimulatedScan : public ::testing::TestWithParam<std::tuple<int, double>> {
 protected:
  void SetUp() override {
    seed_ = static_cast<std::uint64_t>(std::get<0>(GetParam()));
    s0_ = std::get<1>(GetParam());
    auto world = sim::generateWorld(sim::WorldConfig{}, seed_, path_.waypoints(0.25));
    ASSERT_TRUE(world) << world.message();
    world_ = std::move(world).value();
    const Eigen::Vector2d p0 = path_.position(s0_);
    const Eigen::Isometry3d T_W_B = sim::poseOnTerrain(world_, robot_, p0.x(), p0.y(), path_.heading(s0_));
    const Eigen::Isometry3d T_W_L = T_W_B * robot_.T_B_L;
    const Scan scan = sim::simulateScan(world_, LaserSensor{}, sim::LaserReturnModel{}, T_W_L, seed_, 0);
    for (std::size_t k = 0; k < scan.cloud_L.size(); ++k)
      if (scan.cloud_L.label[k] == PointLabel::Ground) ground_W_.points.push_back(T_W_L * scan.cloud_L.points[k]);
  }

  Errors errors(const TerrainModel& model) const {
    Errors e;
    double sum2 = 0.0;
    for (double s = s0_; s <= std::min(s0_ + 6.0, path_.length_m()); s += 0.05) {
      const Eigen::Vector2d p = path_.position(s);
      const double yaw = path_.heading(s);
      const Eigen::Isometry3d T = sim::poseOnTerrain(world_, robot_, p.x(), p.y(), yaw);
      const EulerZYX truth = eulerFromRotation(T.linear());
      const auto pred = model.predict(T.translation(), yaw);
      EXPECT_TRUE(pred.has_value()) << "s = " << s;
      if (!pred) continue;
      const double dp = pred->attitude.pitch_rad - truth.pitch_rad, dr = pred->attitude.roll_rad - truth.roll_rad;
      sum2 += dp * dp + dr * dr;
      e.max_angle = std::max({e.max_angle, std::abs(dp), std::abs(dr)});
      if (pred->has_height) e.max_z = std::max(e.max_z, std::abs(pred->z_m - T.translation().z()));
      e.samples += 2;
    }
    e.rms_angle = std::sqrt(sum2 / std::max(e.samples, 1));
    return e;
  }

  std::vector<Eigen::Vector2d> plannedPathAhead() const {
    std::vector<Eigen::Vector2d> ahead;
    for (double s = s0_; s <= std::min(s0_ + 6.5, path_.length_m()); s += 0.25) ahead.push_back(path_.position(s));
    return ahead;
  }

  const sim::PlannedPath path_{15.0, 0.0, 25.0 * kDeg};  // the simulator's default path
  double s0_ = 0.0;
  const RobotGeometry robot_ = sim::defaultSimulatedRobot();
  std::uint64_t seed_ = 1;
  sim::World world_;
  PointCloud ground_W_;
};

TEST_P(TerrainOnSimulatedScan, SurfaceModelPredictsTheContactAttitudeWithinAFewTenthsOfADegree) {
  // Measured when the defaults were chosen (seeds 1-3, scans at 0 and 6 m): RMS 0.02-0.06 deg, worst
  // 0.06-0.17 deg, z within 2.4 mm. The bounds leave room for other seeds, not for a regression to the
  // 0.1-0.2 deg RMS of small plane fits.
  const auto model = SurfaceTerrainModel::build(ground_W_, robot_, SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const Errors e = errors(*model);
  std::cout << "seed " << seed_ << ", scan at " << s0_ << " m, " << ground_W_.size() << " ground points: surface RMS "
            << e.rms_angle / kDeg << " deg, max " << e.max_angle / kDeg << " deg, max |z| " << e.max_z << " m\n";
  EXPECT_GT(e.samples, 200);
  EXPECT_LT(e.rms_angle, 0.1 * kDeg);
  EXPECT_LT(e.max_angle, 0.3 * kDeg);
  EXPECT_LT(e.max_z, 0.005);
}

TEST_P(TerrainOnSimulatedScan, PaperModelIsLimitedByItsLinesButCoversThePath) {
  // The paper's lines (pitch of y, roll of z) cannot follow the hills: 0.4-0.8 deg RMS when measured.
  const auto model = PaperTerrainModel::build(ground_W_, plannedPathAhead(), robot_, PaperTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const Errors e = errors(*model);
  std::cout << "seed " << seed_ << ", scan at " << s0_ << " m: paper RMS " << e.rms_angle / kDeg << " deg, max "
            << e.max_angle / kDeg << " deg over " << model->triangles().size() << " triangles\n";
  EXPECT_GT(model->triangles().size(), 30u);
  EXPECT_LT(e.rms_angle, 1.5 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(SeedsAndStops, TerrainOnSimulatedScan,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(0.0, 6.0)));

}  // namespace
}  // namespace tilam

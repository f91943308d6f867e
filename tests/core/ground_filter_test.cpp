// Ground separation (eq. 4-5, docs/method.md §Ground separation): synthetic scan lines with known ground, the rules
// that guard against trunks and tree tops, pseudo scan lines, errors, and real SemanticKITTI frames.
#include "tilam/core/ground/ground_filter.h"

#include "real_data.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace tilam {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

// A radial scan line from the sensor at (0, 0, sensor_height) along azimuth_rad: one point every step_m of
// horizontal range from r0 to r1 on the profile z = height(r), plus uniform noise of +-noise_m, all marked with
// the truth `label`. The seed of classifyGround is the origin.
struct Line {
  double azimuth_rad = 0.0;
  std::int32_t id = 0;
};

void addProfile(PointCloud& cloud, const Line& line, double r0, double r1, double step_m,
                const std::function<double(double)>& height, PointLabel label, double noise_m = 0.0,
                std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-noise_m, noise_m);
  for (double r = r0; r <= r1 + 1e-9; r += step_m) {
    cloud.points.emplace_back(r * std::cos(line.azimuth_rad), r * std::sin(line.azimuth_rad), height(r) + noise(rng));
    cloud.line.push_back(line.id);
    cloud.label.push_back(label);
  }
}

// A vertical surface (trunk, wall) at range r from z0 to z1, one point every step_m of height. The range grows
// by 0.1 mm per point, as if the surface leaned away a little: no two points tie in range.
void addVertical(PointCloud& cloud, const Line& line, double r, double z0, double z1, double step_m) {
  for (double z = z0; z <= z1 + 1e-9; z += step_m, r += 1e-4) {
    cloud.points.emplace_back(r * std::cos(line.azimuth_rad), r * std::sin(line.azimuth_rad), z);
    cloud.line.push_back(line.id);
    cloud.label.push_back(PointLabel::NonGround);
  }
}

// A level profile at height h.
std::function<double(double)> level(double h) {
  return [h](double) { return h; };
}

const Eigen::Vector3d kSensor(0.0, 0.0, 0.5);
const Eigen::Vector3d kSeed(0.0, 0.0, 0.0);

std::vector<PointLabel> classify(const PointCloud& cloud, const GroundFilterSettings& settings = {}) {
  Result<std::vector<PointLabel>> labels = classifyGround(cloud, kSensor, kSeed, settings);
  EXPECT_TRUE(labels.isOk()) << labels.message();
  return labels.isOk() ? *labels : std::vector<PointLabel>(cloud.size(), PointLabel::Unknown);
}

double range(const Eigen::Vector3d& p) { return p.head<2>().norm(); }

TEST(GroundFilter, FlatNoisyLineIsAllGround) {
  PointCloud cloud;
  addProfile(cloud, {}, 0.4, 30.0, 0.03, level(0.0), PointLabel::Ground, 0.01);
  const std::vector<PointLabel> labels = classify(cloud);
  EXPECT_EQ(std::count(labels.begin(), labels.end(), PointLabel::Ground), static_cast<long>(cloud.size()));
}

TEST(GroundFilter, SlopeUnderTheLimitIsGround) {
  const GroundFilterSettings settings;
  const double slope = 0.8 * settings.limit_slope;
  for (const double sign : {1.0, -1.0}) {  // uphill and downhill
    PointCloud cloud;
    const auto incline = [&](double r) { return sign * slope * r; };
    addProfile(cloud, {}, 0.4, 20.0, 0.05, incline, PointLabel::Ground, 0.005);
    const std::vector<PointLabel> labels = classify(cloud, settings);
    EXPECT_EQ(std::count(labels.begin(), labels.end(), PointLabel::Ground), static_cast<long>(cloud.size()))
        << "sign " << sign;
  }
}

TEST(GroundFilter, SlopeOverTheLimitIsNotGround) {
  const GroundFilterSettings settings;
  const double steep = 1.5 * settings.limit_slope;
  PointCloud cloud;
  const auto height = [&](double r) { return r < 5.0 ? 0.0 : steep * (r - 5.0); };
  addProfile(cloud, {}, 0.4, 12.0, 0.02, height, PointLabel::Ground);
  const std::vector<PointLabel> labels = classify(cloud, settings);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    // Flat part: ground. Ramp: ground at most up to limit_slope * min_run_m above its foot (eq. 5's shortest run).
    if (range(p) < 5.0) {
      EXPECT_EQ(labels[i], PointLabel::Ground) << "r " << range(p);
    }
    if (p.z() > settings.limit_slope * settings.min_run_m + 1e-9) {
      EXPECT_EQ(labels[i], PointLabel::NonGround) << "r " << range(p) << " z " << p.z();
    }
  }
}

TEST(GroundFilter, CurbIsCrossedButAStepOverLimitDzIsNot) {
  const GroundFilterSettings settings;
  for (const double step : {0.15, 0.5}) {  // a curb (under limit_dz_m) and a platform edge (over it)
    PointCloud cloud;
    const Line line;
    addProfile(cloud, line, 0.4, 5.0, 0.05, level(0.0), PointLabel::Ground);
    addVertical(cloud, line, 5.0, 0.02, step - 0.02, 0.02);  // the face of the step
    addProfile(cloud, line, 5.05, 15.0, 0.05, level(step), PointLabel::Ground);
    const std::vector<PointLabel> labels = classify(cloud, settings);
    const bool crossable = step < settings.limit_dz_m;
    // Beyond the run the slope test needs for the step height, the upper level is ground iff the step is a curb.
    const double run_needed = step / settings.limit_slope;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d& p = cloud.points[i];
      if (range(p) < 5.0) {
        EXPECT_EQ(labels[i], PointLabel::Ground) << "step " << step << " r " << range(p);
      }
      if (range(p) > 5.0 + run_needed + 0.05 && p.z() == step) {
        EXPECT_EQ(labels[i], crossable ? PointLabel::Ground : PointLabel::NonGround)
            << "step " << step << " r " << range(p);
      }
    }
  }
}

TEST(GroundFilter, TreeTopAfterJumpIsNotGround) {
  // Ground, a trunk up to 3 m, the flat top of a crown at 3 m, then ground again behind the tree. Compared with
  // the previous raw point, the flat top would be "ground" (each step is tiny); compared with the last accepted
  // ground point it is 3 m up.
  PointCloud cloud;
  const Line line;
  addProfile(cloud, line, 0.4, 5.0, 0.05, level(0.0), PointLabel::Ground);
  addVertical(cloud, line, 5.0, 0.0, 3.0, 0.02);
  addProfile(cloud, line, 5.02, 8.0, 0.02, level(3.0), PointLabel::NonGround);
  addProfile(cloud, line, 8.5, 20.0, 0.1, level(0.0), PointLabel::Ground);
  const GroundFilterSettings settings;
  const std::vector<PointLabel> labels = classify(cloud, settings);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d& p = cloud.points[i];
    if (p.z() > settings.limit_slope * settings.min_run_m) {
      EXPECT_EQ(labels[i], PointLabel::NonGround) << "r " << range(p) << " z " << p.z();
    }
    if (cloud.label[i] == PointLabel::Ground) {
      EXPECT_EQ(labels[i], PointLabel::Ground) << "r " << range(p);
    }
  }
}

TEST(GroundFilter, HillsideBehindAGapStaysGroundButACrownAtTheSameRangeDoesNot) {
  // A 20 deg hillside with a 4 m occlusion gap: at the far side of the gap the ground is 1.5 m higher than
  // the last accepted point (5 x limit_dz_m), yet on the same slope -- ground. In a second line at the same
  // ranges, a flat crown 2 m above the (flat) ground behind a gap is not.
  const GroundFilterSettings settings;
  const double slope = std::tan(20.0 * kDeg);
  ASSERT_LT(slope, settings.limit_slope);
  PointCloud cloud;
  const Line hill{0.0, 0}, flat{90.0 * kDeg, 1};
  const auto hillside = [&](double r) { return slope * r; };
  addProfile(cloud, hill, 0.4, 6.0, 0.05, hillside, PointLabel::Ground, 0.005, 1);
  addProfile(cloud, hill, 10.0, 20.0, 0.1, hillside, PointLabel::Ground, 0.005, 2);
  addProfile(cloud, flat, 0.4, 6.0, 0.05, level(0.0), PointLabel::Ground, 0.005, 3);
  addProfile(cloud, flat, 10.0, 12.0, 0.05, level(2.0), PointLabel::NonGround, 0.0, 4);
  const std::vector<PointLabel> labels = classify(cloud, settings);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    EXPECT_EQ(labels[i], cloud.label[i]) << "line " << cloud.line[i] << " r " << range(cloud.points[i]);
}

// Radial lines at azimuths in the middle of the 1 deg pseudo-line bins, each a different profile.
PointCloud fanOfLines() {
  PointCloud cloud;
  for (int k = 0; k < 36; ++k) {
    const Line line{(10.0 * k + 0.5) * kDeg - M_PI, k};
    const double slope = 0.04 * (k % 9), step = 0.1 * (k % 3);
    const auto near = [&](double r) { return slope * r; };
    const auto far = [&](double r) { return slope * r + step; };
    const auto seed = static_cast<std::uint32_t>(k);
    addProfile(cloud, line, 0.4, 6.0, 0.04, near, PointLabel::Ground, 0.01, seed);
    addVertical(cloud, line, 6.0, slope * 6.0, slope * 6.0 + 1.0 + step, 0.03);  // a wall in front of a gap
    addProfile(cloud, line, 9.0, 25.0, 0.2, far, PointLabel::Ground, 0.01, seed + 100);
  }
  return cloud;
}

TEST(GroundFilter, PseudoScanLinesEqualScanLinesWhenEachBinHoldsOneLine) {
  const PointCloud with_lines = fanOfLines();
  PointCloud without_lines = with_lines;
  without_lines.line.clear();
  const std::vector<PointLabel> a = classify(with_lines), b = classify(without_lines);
  EXPECT_EQ(a, b);
  GroundFilterSettings pseudo;
  pseudo.use_scan_lines = false;
  EXPECT_EQ(classify(with_lines, pseudo), a);
  const GroundScore score = scoreGround(a, with_lines.label);
  EXPECT_GE(score.precision, 0.97);
  EXPECT_GE(score.recall, 0.97);
}

TEST(GroundFilter, LabelsFollowTheInputOrderWhateverItIs) {
  const PointCloud cloud = fanOfLines();
  const std::vector<PointLabel> labels = classify(cloud);
  std::vector<std::size_t> perm(cloud.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  PointCloud shuffled;
  for (const std::size_t i : perm) {
    shuffled.points.push_back(cloud.points[i]);
    shuffled.line.push_back(cloud.line[i]);
  }
  const std::vector<PointLabel> shuffled_labels = classify(shuffled);
  for (std::size_t k = 0; k < perm.size(); ++k) ASSERT_EQ(shuffled_labels[k], labels[perm[k]]) << k;
}

TEST(GroundFilter, PointsWithoutALineGoToPseudoLines) {
  PointCloud cloud = fanOfLines();
  const std::vector<PointLabel> all_lines = classify(cloud);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.line[i] % 2 == 1) cloud.line[i] = -1;
  EXPECT_EQ(classify(cloud), all_lines);
}

TEST(GroundFilter, EmptyCloudGivesNoLabels) {
  Result<std::vector<PointLabel>> labels = classifyGround(PointCloud{}, kSensor, kSeed);
  ASSERT_TRUE(labels.isOk()) << labels.message();
  EXPECT_TRUE(labels->empty());
}

TEST(GroundFilter, NonFiniteInputIsAnError) {
  PointCloud cloud;
  addProfile(cloud, {}, 0.4, 2.0, 0.1, level(0.0), PointLabel::Ground);
  cloud.points[3].z() = std::numeric_limits<double>::quiet_NaN();
  Result<std::vector<PointLabel>> labels = classifyGround(cloud, kSensor, kSeed);
  ASSERT_FALSE(labels.isOk());
  EXPECT_NE(labels.message().find("point 3"), std::string::npos) << labels.message();

  cloud.points[3].z() = 0.0;
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(classifyGround(cloud, Eigen::Vector3d(inf, 0, 0), kSeed).isOk());
  EXPECT_FALSE(classifyGround(cloud, kSensor, Eigen::Vector3d(0, std::nan(""), 0)).isOk());
  EXPECT_FALSE(classifyGroundInSensorFrame(cloud, std::nan("")).isOk());
  EXPECT_FALSE(classifyGroundInSensorFrame(cloud, -1.0).isOk());
  cloud.line.pop_back();  // attribute size mismatch
  Result<std::vector<PointLabel>> mismatch = classifyGround(cloud, kSensor, kSeed);
  ASSERT_FALSE(mismatch.isOk());
  EXPECT_NE(mismatch.message().find("line"), std::string::npos) << mismatch.message();
}

TEST(GroundFilter, BadSettingsAreRejectedByName) {
  struct Case {
    const char* field;
    std::function<void(GroundFilterSettings&)> spoil;
  };
  const Case cases[] = {
      {"limit_dz_m", [](GroundFilterSettings& s) { s.limit_dz_m = 0.0; }},
      {"limit_dz_m", [](GroundFilterSettings& s) { s.limit_dz_m = std::nan(""); }},
      {"limit_slope", [](GroundFilterSettings& s) { s.limit_slope = -0.5; }},
      {"min_run_m", [](GroundFilterSettings& s) { s.min_run_m = -0.1; }},
      {"gradient_run_m", [](GroundFilterSettings& s) { s.gradient_run_m = 0.0; }},
      {"pseudo_line_bin_deg", [](GroundFilterSettings& s) { s.pseudo_line_bin_deg = 0.0; }},
      {"pseudo_line_bin_deg", [](GroundFilterSettings& s) { s.pseudo_line_bin_deg = 400.0; }},
  };
  EXPECT_TRUE(GroundFilterSettings{}.validate().isOk());
  PointCloud cloud;
  addProfile(cloud, {}, 0.4, 2.0, 0.1, level(0.0), PointLabel::Ground);
  for (const Case& c : cases) {
    GroundFilterSettings s;
    c.spoil(s);
    const Status status = s.validate();
    ASSERT_FALSE(status.isOk()) << c.field;
    EXPECT_NE(status.message().find(c.field), std::string::npos) << status.message();
    EXPECT_FALSE(classifyGround(cloud, kSensor, kSeed, s).isOk()) << c.field;
  }
}

TEST(GroundFilter, ScoreCountsAgainstTruthAndSkipsUnknown) {
  using L = PointLabel;
  const std::vector<L> predicted = {L::Ground, L::Ground, L::NonGround, L::NonGround, L::Ground, L::Unknown};
  const std::vector<L> truth = {L::Ground, L::NonGround, L::Ground, L::NonGround, L::Unknown, L::Ground};
  const GroundScore s = scoreGround(predicted, truth);
  EXPECT_EQ(s.true_positive, 1u);
  EXPECT_EQ(s.false_positive, 1u);
  EXPECT_EQ(s.false_negative, 2u);  // a predicted Unknown is "not Ground"
  EXPECT_EQ(s.true_negative, 1u);
  EXPECT_EQ(s.scored, 5u);
  EXPECT_DOUBLE_EQ(s.precision, 0.5);
  EXPECT_DOUBLE_EQ(s.recall, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.f1, 2.0 * 0.5 * (1.0 / 3.0) / (0.5 + 1.0 / 3.0));
  EXPECT_THROW(scoreGround({L::Ground}, {}), std::invalid_argument);
}

TEST(GroundFilter, SensorHeightIsTheDensestLayerBelowTheSensor) {
  PointCloud cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {  // road 1.73 m below, +-2 cm
    const double r = 4.0 + 20.0 * (0.5 + 0.5 * u(rng)), a = M_PI * u(rng);
    cloud.points.emplace_back(r * std::cos(a), r * std::sin(a), -1.73 + 0.02 * u(rng));
  }
  for (int i = 0; i < 8000; ++i)  // a building wall from the road up to 5 m
    cloud.points.emplace_back(10.0, 10.0 * u(rng), -1.73 + 3.36 * (1.0 + u(rng)));
  Result<double> h = estimateSensorHeight(cloud);
  ASSERT_TRUE(h.isOk()) << h.message();
  EXPECT_NEAR(*h, 1.73, 0.01);
  EXPECT_FALSE(estimateSensorHeight(PointCloud{}).isOk());
}

// ---------------------------------------------------------------------------------------------------------
// SemanticKITTI (sequence 00, frames 0-2): see the data folder's README. Ground = road 40, parking 44,
// sidewalk 48, other-ground 49, lane-marking 60, terrain 72 (Patchwork++'s convention); unlabeled 0, outlier 1
// and vegetation 70 are not scored.

const fs::path kKitti = test::realData("kitti00-semantickitti-6frames");

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The .bin points (float32 x y z reflectance) with the .label classes (lower 16 bits of a uint32) as truth.
PointCloud readKittiFrame(const std::string& frame) {
  const std::string bin = slurp(kKitti / (frame + ".bin")), label = slurp(kKitti / (frame + ".label"));
  EXPECT_EQ(bin.size() % 16, 0u);
  EXPECT_EQ(bin.size() / 16, label.size() / 4) << frame;
  PointCloud cloud;
  const std::size_t n = std::min(bin.size() / 16, label.size() / 4);
  for (std::size_t i = 0; i < n; ++i) {
    float xyz[3];
    std::uint32_t cls = 0;
    std::memcpy(xyz, bin.data() + 16 * i, sizeof xyz);
    std::memcpy(&cls, label.data() + 4 * i, sizeof cls);
    cls &= 0xffffu;
    cloud.points.emplace_back(xyz[0], xyz[1], xyz[2]);
    const bool unscored = cls == 0 || cls == 1 || cls == 70;
    const bool ground = cls == 40 || cls == 44 || cls == 48 || cls == 49 || cls == 60 || cls == 72;
    cloud.label.push_back(unscored ? PointLabel::Unknown : ground ? PointLabel::Ground : PointLabel::NonGround);
  }
  return cloud;
}

TEST(GroundFilter, KittiFramesReachPrecisionAndRecallOf095) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  for (const char* frame : {"000000", "000001", "000002"}) {
    const PointCloud cloud = readKittiFrame(frame);
    ASSERT_GT(cloud.size(), 100000u) << frame;
    // The HDL-64 is 1.73 m above the road (KITTI's setup); the estimate from the data must agree.
    Result<double> height = estimateSensorHeight(cloud);
    ASSERT_TRUE(height.isOk()) << height.message();
    EXPECT_NEAR(*height, 1.73, 0.05) << frame;
    for (const double h : {1.73, *height}) {
      Result<std::vector<PointLabel>> labels = classifyGroundInSensorFrame(cloud, h);
      ASSERT_TRUE(labels.isOk()) << labels.message();
      const GroundScore s = scoreGround(*labels, cloud.label);
      EXPECT_GE(s.precision, 0.95) << frame << " height " << h;
      EXPECT_GE(s.recall, 0.95) << frame << " height " << h;
      std::cout << "KITTI " << frame << " sensor height " << h << " m: precision " << s.precision << ", recall "
                << s.recall << " (" << s.scored << " points scored)\n";
    }
  }
}

}  // namespace
}  // namespace tilam

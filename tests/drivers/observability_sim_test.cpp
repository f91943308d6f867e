// The terrain's observability of position (core/terrain/observability.h, core/pipeline/run_observability.h) on
// simulated sessions: the per-node map of a fitted surface model against the information of the world's true
// contact model, report.json's section, and the EKF's along-track consistency at the markers.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <tuple>
#include <utility>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/core/rotation.h"
#include "tilam/core/terrain/observability.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/robot_on_terrain.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/drivers/sim/world_generator.h"
#include "tilam/io/results_store.h"
#include "tilam/io/terrain_store.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

// The information of the simulator's own contact model (poseOnTerrain on the true soil) at (x, y, yaw): its
// pitch and roll differentiated by central differences, with the noise R of the fitted model's constraint there.
Eigen::Matrix2d trueInformation(const sim::World& world, const RobotGeometry& robot, const Eigen::Vector2d& p,
                                double yaw, const Eigen::Matrix2d& R) {
  const double h = 0.01;
  Eigen::Matrix2d J;
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector2d plus = p, minus = p;
    plus[c] += h;
    minus[c] -= h;
    const EulerZYX a = eulerFromRotation(sim::poseOnTerrain(world, robot, plus.x(), plus.y(), yaw).linear());
    const EulerZYX b = eulerFromRotation(sim::poseOnTerrain(world, robot, minus.x(), minus.y(), yaw).linear());
    J(0, c) = (a.pitch_rad - b.pitch_rad) / (2.0 * h);
    J(1, c) = (a.roll_rad - b.roll_rad) / (2.0 * h);
  }
  return J.transpose() * R.inverse() * J;
}

TEST(ObservabilitySim, NodeMapOfAFittedModelMatchesTheTrueSurfaceWhereWellCovered) {
  // The paper world (seed 1, relief 1 and 3), the scan at the start of the path, the nodes measured by the fit
  // within 1 m of the next 6 m of planned path, with the path's heading.
  const sim::PlannedPath path{15.0, 0.0, 25.0 * kDeg};
  const RobotGeometry robot = sim::defaultSimulatedRobot();
  for (double relief : {1.0, 3.0}) {
    sim::WorldConfig world_config;
    world_config.relief = relief;
    auto world = sim::generateWorld(world_config, 1, path.waypoints(0.25));
    ASSERT_TRUE(world) << world.message();
    const Eigen::Isometry3d T_W_B = sim::poseOnTerrain(*world, robot, 0.0, 0.0, path.heading(0.0));
    const Eigen::Isometry3d T_W_L = T_W_B * robot.T_B_L;
    const Scan scan = sim::simulateScan(*world, LaserSensor{}, sim::LaserReturnModel{}, T_W_L, 1, 0);
    PointCloud ground_W;
    for (std::size_t k = 0; k < scan.cloud_L.size(); ++k)
      if (scan.cloud_L.label[k] == PointLabel::Ground) ground_W.points.push_back(T_W_L * scan.cloud_L.points[k]);
    const auto model = SurfaceTerrainModel::build(ground_W, robot, SurfaceTerrainSettings{});
    ASSERT_TRUE(model) << model.message();
    const auto nearest_s = [&](const Eigen::Vector2d& xy) {
      double best = 1e300, s_best = 0.0;
      for (double s = 0.0; s <= path.length_m(); s += 0.05) {
        const double d = (path.position(s) - xy).squaredNorm();
        if (d < best) best = d, s_best = s;
      }
      return std::make_pair(s_best, std::sqrt(best));
    };
    const HeadingFunction heading = [&](const Eigen::Vector2d& xy) { return path.heading(nearest_s(xy).first); };
    const EkfSettings settings;
    const ObservabilityMap map = observabilityMap(*model, heading, settings, 12);
    const SurfaceTerrainGrid& g = model->grid();
    double sum_log2 = 0.0, worst_log = 0.0, sum_model = 0.0, sum_true = 0.0;
    int nodes = 0;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t k = g.index(i, j);
        if (g.state[k] != TerrainNodeState::Measured || std::isnan(map.along_information[k])) continue;
        const Eigen::Vector2d p = g.nodePosition(i, j);
        const auto [s, d] = nearest_s(p);
        if (d > 1.0 || s > 6.0) continue;
        const double yaw = map.heading_rad[k];
        const auto prediction = model->predict(Eigen::Vector3d(p.x(), p.y(), 0.0), yaw);
        ASSERT_TRUE(prediction);
        const double floor2 = settings.terrain_min_angle_sigma_rad * settings.terrain_min_angle_sigma_rad;
        const Eigen::Matrix2d R = Eigen::Vector2d(prediction->sigma[1] * prediction->sigma[1] + floor2,
                                                  prediction->sigma[2] * prediction->sigma[2] + floor2)
                                      .asDiagonal();
        const Eigen::Matrix2d truth = trueInformation(*world, robot, p, yaw, R);
        const Eigen::Vector2d h(std::cos(yaw), std::sin(yaw));
        const double along_true = h.dot(truth * h), along_model = map.along_information[k];
        // Compared as sigmas (square roots of information), in log ratio, with the information of a 1 m sigma
        // added to both: where the truth is nearly flat along the heading a relative comparison means nothing.
        const double log_ratio = std::log(std::sqrt(along_model + 1.0) / std::sqrt(along_true + 1.0));
        sum_log2 += log_ratio * log_ratio;
        worst_log = std::max(worst_log, std::abs(log_ratio));
        sum_model += along_model;
        sum_true += along_true;
        ++nodes;
      }
    const double rms_log = std::sqrt(sum_log2 / std::max(nodes, 1));
    std::cout << "relief " << relief << ": " << nodes << " nodes along the path; along-track information per "
              << "constraint, mean model " << sum_model / nodes << " / true " << sum_true / nodes << " 1/m^2 (sigma "
              << 1.0 / std::sqrt(sum_model / nodes) << " / " << 1.0 / std::sqrt(sum_true / nodes)
              << " m); sigma log ratio RMS " << rms_log << ", worst " << worst_log << "\n";
    ASSERT_GT(nodes, 20);
    // The path's total information, the figure that matters for the filter, within 25 %; node by node the
    // sigmas within 25 % RMS (the model's curvature is that of 2 m fits of grass-covered soil).
    EXPECT_NEAR(sum_model / sum_true, 1.0, 0.25) << "relief " << relief;
    EXPECT_LT(rms_log, std::log(1.25)) << "relief " << relief;

    // io writes the map for a GUI: rows of the grid, null where not covered, values as computed.
    const nlohmann::json written = nlohmann::json::parse(formatObservabilityMapJson(map));
    ASSERT_EQ(written["along_information"].size(), static_cast<std::size_t>(g.ny));
    ASSERT_EQ(written["along_information"][0].size(), static_cast<std::size_t>(g.nx));
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const double v = map.best_along_information[g.index(i, j)];
        const nlohmann::json& w = written["best_along_information"][j][i];
        if (std::isnan(v)) {
          EXPECT_TRUE(w.is_null());
        } else {
          EXPECT_EQ(w.get<double>(), v);
          EXPECT_LE(map.worst_along_information[g.index(i, j)], v);
        }
      }
  }
}

// The paper scenario with a 1 deg laser (as pipeline_sim_test), slip F and relief K.
Session simulateSession(std::uint64_t seed, double slip, double relief) {
  sim::SimulatorConfig config = sim::scenarioConfig("paper", seed).value();
  config.laser.turntable_step_deg = 1.0;
  config.laser.beam_step_deg = 1.0;
  config.odometry.slip_fraction = slip;
  config.world.relief = relief;
  Result<Session> session = sim::simulate(config);
  EXPECT_TRUE(session) << session.message();
  return std::move(session).value();
}

PipelineResult runTilam(const Session& session, bool estimate_scale = false) {
  PipelineSettings settings;
  settings.method = LocalizationMethod::Tilam;
  settings.ekf.estimate_odometry_scale = estimate_scale;
  Result<PipelineResult> result = runPipeline(session, settings);
  EXPECT_TRUE(result) << result.message();
  return std::move(result).value();
}

// The chi-square interval of the mean of N independent chi-square(1) variables, by Wilson and Hilferty
// (chi2_N / N is about (1 - 2/(9N) + z sqrt(2/(9N)))^3, z the normal quantile): at z = 2.576 the two-sided
// 99 % interval.
std::pair<double, double> meanChiSquareInterval(int n, double z) {
  const double a = 2.0 / (9.0 * n);
  return {std::pow(1.0 - a - z * std::sqrt(a), 3), std::pow(1.0 - a + z * std::sqrt(a), 3)};
}

TEST(ObservabilitySim, ChiSquareIntervalOfTheMeanIsRight) {
  // Against tabulated quantiles: chi2_{0.005}(100) = 67.33, chi2_{0.995}(100) = 140.17.
  const auto [lo, hi] = meanChiSquareInterval(100, 2.5758);
  EXPECT_NEAR(lo * 100, 67.33, 0.2);
  EXPECT_NEAR(hi * 100, 140.17, 0.3);
}

// The EKF's along-track NEES at the 12 markers of each of 8 seeds: e = (estimate - truth) . h with h the estimate's
// heading, sigma^2 = h^T C_xy h from the filter's covariance at the marker's pose. For a consistent filter each
// e^2 / sigma^2 is chi-square(1). We treat the markers as independent (they are not: along one run the error is a
// random walk between the ICP merges, so the effective number of samples is smaller and the interval of
// meanChiSquareInterval is too narrow rather than too wide) and take the two-sided 99 % interval of the mean of N.
struct Nees {
  double mean = 0.0;
  int n = 0;
  double lo = 0.0, hi = 0.0;  // the 99 % interval for a consistent filter
};

Nees alongTrackNees(double slip, double relief, bool estimate_scale) {
  double sum = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const Session session = simulateSession(seed, slip, relief);
    const PipelineResult r = runTilam(session, estimate_scale);
    EXPECT_EQ(r.position_covariance_xy_m2.size(), r.trajectory.size());
    if (r.position_covariance_xy_m2.size() != r.trajectory.size()) return {};
    double run_sum = 0.0;
    int run_n = 0;
    for (const Marker& m : session.markers) {
      // The pose nearest in time (10 Hz: 5 ms at 0.1 m/s is half a millimetre).
      const auto it = std::lower_bound(r.trajectory.begin(), r.trajectory.end(), m.t_s,
                                       [](const StampedPose& p, double t) { return p.t_s < t; });
      if (it == r.trajectory.end()) continue;
      const std::size_t k = static_cast<std::size_t>(it - r.trajectory.begin());
      const double yaw = eulerFromRotation(r.trajectory[k].T_W_B.linear()).yaw_rad;
      const Eigen::Vector2d h(std::cos(yaw), std::sin(yaw));
      const double e = h.dot(r.trajectory[k].T_W_B.translation().head<2>() - m.position_W.head<2>());
      run_sum += e * e / h.dot(r.position_covariance_xy_m2[k] * h);
      ++run_n;
    }
    std::cout << "slip " << slip << ", relief " << relief << (estimate_scale ? ", scale state" : "") << ", seed "
              << seed << ": along-track NEES " << run_sum / run_n << " over " << run_n << " markers\n";
    // The report's per-interval figures, for the record.
    const RunObservability o = runObservability(r, session.ground_truth);
    for (const IntervalObservability& i : o.intervals)
      std::cout << "  interval " << i.interval << " (" << i.distance_m << " m, " << i.constraints
                << " constraints): terrain-only along sigma " << i.terrain_along_sigma_m << " m, odometry drift "
                << i.odometry_drift_sigma_m << " m, EKF along sigma " << i.ekf_along_sigma_m << " m, along error "
                << (i.along_error_m ? *i.along_error_m : std::nan("")) << " m\n";
    sum += run_sum;
    n += run_n;
  }
  Nees out;
  out.n = n;
  out.mean = n > 0 ? sum / n : 0.0;
  std::tie(out.lo, out.hi) = meanChiSquareInterval(std::max(n, 1), 2.5758);
  std::cout << "slip " << slip << ", relief " << relief << (estimate_scale ? ", scale state" : "")
            << ": mean along-track NEES " << out.mean << " over " << n << " markers; 99 % interval for a consistent "
            << "filter [" << out.lo << ", " << out.hi << "]\n";
  return out;
}

TEST(ObservabilitySim, AlongTrackNeesOfTheDefaultFilterIsWithinTheUpperChiSquareBound) {
  // Overconfidence, the failure that makes the filter gate good measurements and trust bad ones, is excluded at
  // 99 %. The lower bound is NOT met, and this test does not pretend it is: the default filter is measurably
  // conservative along track (mean NEES 0.34 at slip 0.03, relief 1 and 0.47 at slip 0.2, relief 3, below the
  // lower end 0.67). The cause is the process model: the default EKF treats the slip as a random walk of the
  // position (density 2 slip^2 tau v^2), whose variance t after a merge exceeds that of the Gauss-Markov slip
  // (the simulator's) by t/tau / (t/tau - 1 + exp(-t/tau)); averaged over a 60 s interval the Gauss-Markov variance
  // is 0.44 of the filter's. With the slip a Gauss-Markov state (the test below) the NEES is 1.0.
  for (const auto& [slip, relief] : {std::pair{0.2, 3.0}, std::pair{0.03, 1.0}}) {
    const Nees nees = alongTrackNees(slip, relief, false);
    ASSERT_GT(nees.n, 80);
    EXPECT_LE(nees.mean, nees.hi) << "slip " << slip << " relief " << relief;
  }
}

TEST(ObservabilitySim, WithTheOdometryScaleStateTheAlongTrackNeesIsConsistent) {
  // The same with --estimate-scale: the slip is then the Gauss-Markov state the simulator draws it from, and the
  // NEES is within the two-sided interval on the paper's conditions.
  const Nees nees = alongTrackNees(0.03, 1.0, true);
  ASSERT_GT(nees.n, 80);
  EXPECT_GE(nees.mean, nees.lo);
  EXPECT_LE(nees.mean, nees.hi);
}

TEST(ObservabilitySim, ReportJsonCarriesTheSectionAndOldReportsReadWithout) {
  const Session session = simulateSession(2, 0.2, 3.0);
  const PipelineResult result = runTilam(session);
  const ProcessReport report = makeReport(session, result);
  ASSERT_EQ(report.observability.intervals.size(), result.intervals.size());
  bool informative = false;
  for (const IntervalObservability& i : report.observability.intervals) {
    EXPECT_GT(i.odometry_drift_sigma_m, 0.0);
    EXPECT_TRUE(i.along_error_m.has_value());
    if (i.constraints > 0 && std::isfinite(i.terrain_along_sigma_m)) informative = true;
  }
  EXPECT_TRUE(informative);
  EXPECT_LT(report.observability.samples.size(), 200u);  // one per constraint, not one per pose

  const fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / ("observability-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string text = formatReportJson(report);
  { std::ofstream(dir / "report.json") << text; }
  const auto read = readReportObservability(dir / "report.json");
  ASSERT_TRUE(read) << read.message();
  ASSERT_TRUE(read->has_value());
  const RunObservability& o = **read;
  ASSERT_EQ(o.intervals.size(), report.observability.intervals.size());
  for (std::size_t k = 0; k < o.intervals.size(); ++k) {
    const IntervalObservability &a = o.intervals[k], &b = report.observability.intervals[k];
    EXPECT_EQ(a.constraints, b.constraints);
    EXPECT_EQ(a.terrain_along_sigma_m, b.terrain_along_sigma_m);  // inf survives as null
    EXPECT_EQ(a.odometry_drift_sigma_m, b.odometry_drift_sigma_m);
    EXPECT_EQ(a.ekf_along_sigma_m, b.ekf_along_sigma_m);
    EXPECT_EQ(a.along_error_m, b.along_error_m);
    EXPECT_EQ(a.information, b.information);
  }
  ASSERT_EQ(o.samples.size(), report.observability.samples.size());
  // A report written before the section: no observability, and not an error.
  nlohmann::json old = nlohmann::json::parse(text);
  old.erase("observability");
  { std::ofstream(dir / "old.json") << old.dump(2); }
  const auto none = readReportObservability(dir / "old.json");
  ASSERT_TRUE(none) << none.message();
  EXPECT_FALSE(none->has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tilam

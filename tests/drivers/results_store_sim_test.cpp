// results_store.h on simulated runs: writeRunResults then readRunResults gives back the run, field by field;
// a damaged results directory is an error naming the damaged file.
#include "tilam/io/results_store.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "tilam/core/pipeline/report.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;

// The paper scenario with a 1 deg laser (6 scans of about 11k points); TILAM with either terrain model and
// ICP-SLAM, each written once.
class ResultsStoreSim : public ::testing::Test {
 protected:
  struct Written {
    PipelineResult result;
    fs::path dir;
  };

  static void SetUpTestSuite() {
    sim::SimulatorConfig config = sim::scenarioConfig("paper", 1).value();
    config.laser.turntable_step_deg = 1.0;
    config.laser.beam_step_deg = 1.0;
    session_ = std::make_unique<Session>(sim::simulate(config).value());
    // Per process: CTest runs the cases of this suite as parallel processes, each with its own SetUpTestSuite.
    root_ = fs::path(TILAM_TEST_OUTPUT_DIR) / ("results-" + std::to_string(::getpid()));
    const fs::path root = root_ / "results";
    fs::remove_all(root_);
    PipelineSettings surface;
    PipelineSettings paper;
    paper.terrain = TerrainModelKind::Paper;
    PipelineSettings icp;
    icp.method = LocalizationMethod::IcpSlam;
    PipelineSettings searched;  // with the initial-position search and its record
    searched.initial_position_error_m = Eigen::Vector3d::Constant(1.0);
    searched.init_search.radius_m = 2.0;
    searched.init_search.window_m = 3.0;
    int k = 0;
    for (const PipelineSettings& s : {surface, paper, icp, searched}) {
      Written& w = written_[k++];
      w.result = runPipeline(*session_, s).value();
      w.dir = root / runVariantName(s);
      ASSERT_TRUE(writeRunResults(w.dir, w.result, makeReport(*session_, w.result)).ok());
    }
  }
  static void TearDownTestSuite() {
    session_.reset();
    fs::remove_all(root_);
  }

  // A copy of run k's directory to damage.
  static fs::path copyOf(int k, const std::string& name) {
    const fs::path dir = root_ / "damaged" / name;
    fs::remove_all(dir);
    fs::create_directories(dir.parent_path());
    fs::copy(written_[k].dir, dir, fs::copy_options::recursive);
    return dir;
  }
  static void truncate(const fs::path& file, double fraction) {
    const std::string text = readWholeFile(file).value();
    std::ofstream(file, std::ios::binary | std::ios::trunc)
        << text.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(text.size())));
  }

  static std::unique_ptr<Session> session_;
  static Written written_[4];
  static fs::path root_;
};
std::unique_ptr<Session> ResultsStoreSim::session_;
ResultsStoreSim::Written ResultsStoreSim::written_[4];
fs::path ResultsStoreSim::root_;

void expectSameSettings(const PipelineSettings& read, const PipelineSettings& written) {
  EXPECT_EQ(read.method, written.method);
  EXPECT_EQ(read.terrain, written.terrain);
  EXPECT_EQ(read.terrain_update, written.terrain_update);
  EXPECT_EQ(read.tilam_spacing_m, written.tilam_spacing_m);
  EXPECT_EQ(read.icp_slam_spacing_m, written.icp_slam_spacing_m);
  EXPECT_EQ(read.scan_spacing_tolerance, written.scan_spacing_tolerance);
  EXPECT_EQ(read.initial_position_error_m, written.initial_position_error_m);
  EXPECT_EQ(read.map_voxel_m, written.map_voxel_m);
  EXPECT_EQ(read.terrain_radius_m, written.terrain_radius_m);
  EXPECT_EQ(read.terrain_voxel_m, written.terrain_voxel_m);
  EXPECT_EQ(read.registration_target_margin_m, written.registration_target_margin_m);
  EXPECT_EQ(read.registration.metric, written.registration.metric);
  EXPECT_EQ(read.registration.voxel_size_m, written.registration.voxel_size_m);
  EXPECT_EQ(read.ground.limit_dz_m, written.ground.limit_dz_m);
  EXPECT_EQ(read.ground.limit_slope, written.ground.limit_slope);
  EXPECT_EQ(read.ground.min_run_m, written.ground.min_run_m);
  EXPECT_EQ(read.ground.gradient_run_m, written.ground.gradient_run_m);
  EXPECT_EQ(read.ground.pseudo_line_bin_deg, written.ground.pseudo_line_bin_deg);
  EXPECT_EQ(read.ground.use_scan_lines, written.ground.use_scan_lines);
  EXPECT_EQ(read.init_search.radius_m, written.init_search.radius_m);
  EXPECT_EQ(read.init_search.window_m, written.init_search.window_m);
}

void expectSameScan(const ScanOutcome& r, const ScanOutcome& w) {
  EXPECT_EQ(r.scan_index, w.scan_index);
  EXPECT_EQ(r.t_s, w.t_s);
  EXPECT_EQ(r.used, w.used);
  EXPECT_EQ(r.odometry_distance_m, w.odometry_distance_m);
  EXPECT_EQ(r.num_points, w.num_points);
  EXPECT_EQ(r.merged, w.merged);
  EXPECT_EQ(r.T_W_B_prior.matrix(), w.T_W_B_prior.matrix());
  EXPECT_EQ(r.T_W_B.matrix(), w.T_W_B.matrix());
  if (!w.used) return;
  EXPECT_EQ(r.num_ground, w.num_ground);
  EXPECT_EQ(r.num_non_ground, w.num_non_ground);
  EXPECT_EQ(r.ground_s, w.ground_s);
  EXPECT_EQ(r.registration_s, w.registration_s);
  EXPECT_EQ(r.map_s, w.map_s);
  ASSERT_EQ(r.ground_score.has_value(), w.ground_score.has_value());
  if (w.ground_score) {
    EXPECT_EQ(r.ground_score->true_positive, w.ground_score->true_positive);
    EXPECT_EQ(r.ground_score->false_positive, w.ground_score->false_positive);
    EXPECT_EQ(r.ground_score->false_negative, w.ground_score->false_negative);
    EXPECT_EQ(r.ground_score->true_negative, w.ground_score->true_negative);
    EXPECT_EQ(r.ground_score->scored, w.ground_score->scored);
    EXPECT_EQ(r.ground_score->precision, w.ground_score->precision);
    EXPECT_EQ(r.ground_score->recall, w.ground_score->recall);
    EXPECT_EQ(r.ground_score->f1, w.ground_score->f1);
  }
  ASSERT_EQ(r.registration.has_value(), w.registration.has_value());
  if (w.registration) {
    const RegistrationResult& a = *r.registration;
    const RegistrationResult& b = *w.registration;
    EXPECT_EQ(a.T_target_source.matrix(), b.T_target_source.matrix());
    EXPECT_EQ(a.converged, b.converged);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.num_source_points, b.num_source_points);
    EXPECT_EQ(a.num_target_points, b.num_target_points);
    EXPECT_EQ(a.num_inliers, b.num_inliers);
    EXPECT_EQ(a.inlier_ratio, b.inlier_ratio);
    EXPECT_EQ(a.rms_m, b.rms_m);
    EXPECT_EQ(a.final_cost, b.final_cost);
    EXPECT_EQ(a.information, b.information);
    EXPECT_EQ(a.information_ratio, b.information_ratio);
    EXPECT_EQ(a.accepted, b.accepted);
    EXPECT_EQ(a.rejection_reason, b.rejection_reason);
    EXPECT_EQ(a.preprocess_s, b.preprocess_s);
    EXPECT_EQ(a.optimize_s, b.optimize_s);
  }
}

// Equal predictions on a grid over the map's extent, at two headings: the models read back are the models.
void expectSamePredictions(const TerrainModel& read, const TerrainModel& written, const PointCloud& map) {
  Eigen::Vector3d lo = map.points[0], hi = map.points[0];
  for (const Eigen::Vector3d& p : map.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  int covered = 0;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j)
      for (double yaw : {0.0, 2.0}) {
        const Eigen::Vector3d p(lo.x() + (hi.x() - lo.x()) * i / 40.0, lo.y() + (hi.y() - lo.y()) * j / 40.0, 0.0);
        const auto a = read.predict(p, yaw);
        const auto b = written.predict(p, yaw);
        ASSERT_EQ(a.has_value(), b.has_value()) << p.transpose();
        if (!b) continue;
        ++covered;
        EXPECT_EQ(a->has_yaw, b->has_yaw);
        EXPECT_EQ(a->has_height, b->has_height);
        EXPECT_EQ(a->attitude.yaw_rad, b->attitude.yaw_rad);
        EXPECT_EQ(a->attitude.pitch_rad, b->attitude.pitch_rad);
        EXPECT_EQ(a->attitude.roll_rad, b->attitude.roll_rad);
        EXPECT_EQ(a->z_m, b->z_m);
        EXPECT_EQ(a->jacobian, b->jacobian);
        EXPECT_EQ(a->sigma, b->sigma);
      }
  EXPECT_GT(covered, 0);
}

TEST_F(ResultsStoreSim, RunsReadBackFieldByField) {
  for (const Written& w : written_) {
    SCOPED_TRACE(w.dir.string());
    Result<PipelineResult> read = readRunResults(w.dir);
    ASSERT_TRUE(read) << read.message();
    const PipelineResult& r = *read;
    expectSameSettings(r.settings, w.result.settings);
    EXPECT_EQ(r.total_s, w.result.total_s);

    ASSERT_EQ(r.trajectory.size(), w.result.trajectory.size());
    for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
      ASSERT_EQ(r.trajectory[i].t_s, w.result.trajectory[i].t_s) << i;
      ASSERT_EQ(r.trajectory[i].T_W_B.translation(), w.result.trajectory[i].T_W_B.translation()) << i;
      ASSERT_TRUE(r.trajectory[i].T_W_B.linear().isApprox(w.result.trajectory[i].T_W_B.linear(), 1e-14)) << i;
    }

    const PointCloud& m = r.map_W;
    ASSERT_EQ(m.size(), w.result.map_W.size());
    EXPECT_EQ(m.label, w.result.map_W.label) << "the ground split";
    EXPECT_EQ(m.line, w.result.map_W.line) << "the scan index";
    EXPECT_EQ(m.intensity, w.result.map_W.intensity);
    for (std::size_t i = 0; i < m.size(); ++i)  // map.pcd stores x y z as F4
      ASSERT_EQ(m.points[i], w.result.map_W.points[i].cast<float>().cast<double>()) << "point " << i;

    ASSERT_EQ(r.scans.size(), w.result.scans.size());
    for (std::size_t i = 0; i < r.scans.size(); ++i) {
      SCOPED_TRACE("scan " + std::to_string(i));
      expectSameScan(r.scans[i], w.result.scans[i]);
    }
    ASSERT_EQ(r.intervals.size(), w.result.intervals.size());
    for (std::size_t i = 0; i < r.intervals.size(); ++i) {
      const IntervalOutcome& a = r.intervals[i];
      const IntervalOutcome& b = w.result.intervals[i];
      EXPECT_EQ(a.t0_s, b.t0_s);
      EXPECT_EQ(a.t1_s, b.t1_s);
      EXPECT_EQ(a.terrain_scan_index, b.terrain_scan_index);
      EXPECT_EQ(a.steps, b.steps);
      EXPECT_EQ(a.terrain_applied, b.terrain_applied);
      EXPECT_EQ(a.terrain_gated, b.terrain_gated);
      EXPECT_EQ(a.terrain_not_covered, b.terrain_not_covered);
      EXPECT_EQ(a.ekf_s, b.ekf_s);
    }

    ASSERT_EQ(r.terrain_models.size(), w.result.terrain_models.size());
    for (std::size_t i = 0; i < r.terrain_models.size(); ++i) {
      const TerrainSnapshot& a = r.terrain_models[i];
      const TerrainSnapshot& b = w.result.terrain_models[i];
      EXPECT_EQ(a.scan_index, b.scan_index);
      EXPECT_EQ(a.build_s, b.build_s);
      ASSERT_EQ(a.surface != nullptr, b.surface != nullptr);
      ASSERT_EQ(a.paper != nullptr, b.paper != nullptr);
      if (b.surface) {
        EXPECT_EQ(a.surface->grid().height_m, b.surface->grid().height_m);
        EXPECT_EQ(a.surface->grid().nx, b.surface->grid().nx);
        EXPECT_EQ(a.surface->grid().origin_W, b.surface->grid().origin_W);
      }
      expectSamePredictions(a.model(), b.model(), w.result.map_W);
    }

    ASSERT_EQ(r.initial_search.has_value(), w.result.initial_search.has_value());
    if (w.result.initial_search) {
      const InitialSearchRecord& a = *r.initial_search;
      const InitialSearchRecord& b = *w.result.initial_search;
      EXPECT_EQ(a.search.status, b.search.status);
      EXPECT_EQ(a.search.reason, b.search.reason);
      EXPECT_EQ(a.search.offset_m, b.search.offset_m);
      if (b.search.covariance_m2.allFinite()) {
        EXPECT_EQ(a.search.covariance_m2, b.search.covariance_m2);
      } else {
        EXPECT_FALSE(a.search.covariance_m2.allFinite());
      }
      EXPECT_EQ(a.search.sigma_m, b.search.sigma_m);
      EXPECT_EQ(a.search.log_likelihood_margin, b.search.log_likelihood_margin);
      EXPECT_EQ(a.search.exclusion_m, b.search.exclusion_m);
      EXPECT_EQ(a.search.peaks, b.search.peaks);
      EXPECT_EQ(a.search.places, b.search.places);
      EXPECT_EQ(a.search.hypotheses, b.search.hypotheses);
      EXPECT_EQ(a.search.covered, b.search.covered);
      EXPECT_EQ(a.search.search_s, b.search.search_s);
      EXPECT_EQ(a.t_s, b.t_s);
      EXPECT_EQ(a.window_m, b.window_m);
      EXPECT_EQ(a.position_before_W, b.position_before_W);
      EXPECT_EQ(a.position_after_W, b.position_after_W);
    }
  }
  EXPECT_TRUE(written_[3].result.initial_search.has_value());
  EXPECT_FALSE(written_[0].result.terrain_models.empty());
  EXPECT_FALSE(written_[1].result.terrain_models.empty());
  EXPECT_TRUE(written_[2].result.terrain_models.empty());  // ICP-SLAM fits no terrain
}

TEST_F(ResultsStoreSim, TruncatedFilesAreErrorsNamingThem) {
  for (const char* file : {"report.json", "trajectory.tum", "map.pcd", "terrain/002.json"}) {
    SCOPED_TRACE(file);
    const fs::path dir = copyOf(0, std::string("truncated-") + fs::path(file).filename().string());
    ASSERT_TRUE(fs::exists(dir / file));
    truncate(dir / file, 0.5);
    Result<PipelineResult> read = readRunResults(dir);
    ASSERT_FALSE(read);
    EXPECT_NE(read.message().find((dir / file).string()), std::string::npos) << read.message();
  }
}

TEST_F(ResultsStoreSim, MissingTerrainModelAndMapOfAnotherSizeAreErrors) {
  const fs::path dir = copyOf(0, "missing-terrain");
  fs::remove(dir / "terrain" / "002.json");
  Result<PipelineResult> read = readRunResults(dir);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find((dir / "terrain" / "002.json").string()), std::string::npos) << read.message();

  const fs::path other = copyOf(0, "other-map");
  fs::copy_file(written_[2].dir / "map.pcd", other / "map.pcd", fs::copy_options::overwrite_existing);
  read = readRunResults(other);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find("map_points"), std::string::npos) << read.message();
}

TEST_F(ResultsStoreSim, OlderReportVersionAsksForARerun) {
  const fs::path dir = copyOf(2, "version-1");
  std::string text = readWholeFile(dir / "report.json").value();
  const std::string key = "\"version\": " + std::to_string(kReportFormatVersion);
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "\"version\": 1");
  ASSERT_TRUE(writeFileAtomically(dir / "report.json", text).ok());
  Result<PipelineResult> read = readRunResults(dir);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find("report.json:"), std::string::npos) << read.message();
  EXPECT_NE(read.message().find("re-run tilam process"), std::string::npos) << read.message();
}

TEST_F(ResultsStoreSim, ABadValueNamesTheFileLineAndKey) {
  const fs::path dir = copyOf(2, "bad-value");
  std::string text = readWholeFile(dir / "report.json").value();
  const std::size_t at = text.find("\"T_W_B_prior\": [");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + std::string("\"T_W_B_prior\": [").size(), "\"x\", ");
  ASSERT_TRUE(writeFileAtomically(dir / "report.json", text).ok());
  Result<PipelineResult> read = readRunResults(dir);
  ASSERT_FALSE(read);
  EXPECT_NE(read.message().find("report.json:"), std::string::npos) << read.message();
  EXPECT_NE(read.message().find("scan_outcomes[0].T_W_B_prior"), std::string::npos) << read.message();
}

}  // namespace
}  // namespace tilam

// The initial-position search in the pipeline (docs/method.md §Initial-position search), on simulated sessions
// against their ground truth: it removes a 1 m initial error on hilly terrain down to its own reported sigma,
// declines on a flat world, and leaves the run bit for bit as it was whenever it does not act.
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

// The paper scenario with a 1 deg laser (as pipeline_sim_test), relief K.
Session simulateSession(std::uint64_t seed, double relief) {
  sim::SimulatorConfig config = sim::scenarioConfig("paper", seed).value();
  config.laser.turntable_step_deg = 1.0;
  config.laser.beam_step_deg = 1.0;
  config.world.relief = relief;
  Result<Session> session = sim::simulate(config);
  EXPECT_TRUE(session) << session.message();
  return std::move(session).value();
}

PipelineResult run(const Session& session, const PipelineSettings& settings) {
  Result<PipelineResult> result = runPipeline(session, settings);
  EXPECT_TRUE(result) << result.message();
  return std::move(result).value();
}

PipelineSettings withError(double e, double search_radius_m) {
  PipelineSettings s;
  s.initial_position_error_m = Eigen::Vector3d::Constant(e);
  s.init_search.radius_m = search_radius_m;
  return s;
}

void expectSameTrajectory(const PipelineResult& a, const PipelineResult& b) {
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t k = 0; k < a.trajectory.size(); ++k) {
    ASSERT_EQ(a.trajectory[k].t_s, b.trajectory[k].t_s);
    ASSERT_TRUE(a.trajectory[k].T_W_B.matrix() == b.trajectory[k].T_W_B.matrix()) << "pose " << k;
  }
  EXPECT_EQ(a.position_sigma_m, b.position_sigma_m);
}

// Horizontal distance of the run to the truth at t.
double horizontalError(const Eigen::Vector3d& position_W, const Session& session, double t_s) {
  const std::optional<Eigen::Isometry3d> truth = interpolatePose(session.ground_truth, t_s);
  EXPECT_TRUE(truth.has_value());
  return (position_W.head<2>() - truth->translation().head<2>()).norm();
}

double largestSigma(const Eigen::Matrix2d& covariance) {
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance).eigenvalues().maxCoeff());
}

// The filter's x-y covariance recorded at tick t.
Eigen::Matrix2d filterCovarianceAt(const PipelineResult& r, double t_s) {
  std::size_t k = 0;
  while (k < r.trajectory.size() && r.trajectory[k].t_s < t_s) ++k;
  EXPECT_LT(k, r.trajectory.size());
  EXPECT_EQ(r.trajectory[k].t_s, t_s);
  return r.position_covariance_xy_m2[k];
}

TEST(InitialSearchSim, FindsAOneMetreErrorOnHillyTerrainToItsOwnSigma) {
  // Relief 3 (the hills three times as steep): the terrain where the EKF's constraint is informative
  // (docs/method.md §Observability), an error of 1 m per axis (1.41 m horizontally), a search radius of 2 m.
  const Session session = simulateSession(1, 3.0);
  const PipelineResult r = run(session, withError(1.0, 2.0));
  ASSERT_TRUE(r.initial_search.has_value());
  const InitialSearchRecord& rec = *r.initial_search;
  std::cout << "search: " << rec.search.reason << "\n";
  // The peak passed every test; the filter then takes it or, agreeing and as certain, keeps its own.
  ASSERT_TRUE(rec.search.accepted() || rec.search.status == InitialSearchStatus::Confirmed) << rec.search.reason;
  EXPECT_GE(rec.search.places, 4u);
  EXPECT_GT(rec.window_m, 3.9);  // the 4 m window, reached before the next scan
  // Where the search put the robot, against its own sigma (posterior plus the window's drift) and the start.
  const Eigen::Vector3d searched(rec.searched_position_W.x(), rec.searched_position_W.y(), 0.0);
  const double searched_error = horizontalError(searched, session, rec.t_s);
  EXPECT_LT(searched_error, 3.0 * largestSigma(rec.searched_covariance_m2) + 0.02);
  EXPECT_LT(searched_error, 0.25 * std::sqrt(2.0));  // far below the 1.41 m it started with
  // The filter after the search, against the sigma it reports then.
  const double after = horizontalError(rec.position_after_W, session, rec.t_s);
  EXPECT_LT(after, 3.0 * largestSigma(filterCovarianceAt(r, rec.t_s)) + 0.02);
  EXPECT_LT(after, 0.25 * std::sqrt(2.0));
}

TEST(InitialSearchSim, ResetsAFilterThatCouldNotRemoveATwoMetreError) {
  // 2 m per axis (2.83 m horizontally), radius 3.5 m: the filter's own constraints leave it metres off, with a
  // covariance that still holds the initial error; the search resets it.
  const Session session = simulateSession(1, 3.0);
  const PipelineResult r = run(session, withError(2.0, 3.5));
  ASSERT_TRUE(r.initial_search.has_value());
  const InitialSearchRecord& rec = *r.initial_search;
  std::cout << "search: " << rec.search.reason << "\n";
  ASSERT_TRUE(rec.search.accepted()) << rec.search.reason;
  const double before = horizontalError(rec.position_before_W, session, rec.t_s);
  const double after = horizontalError(rec.position_after_W, session, rec.t_s);
  std::cout << "horizontal error " << before << " -> " << after << " m\n";
  EXPECT_GT(before, 1.0) << "the filter alone did remove the error: the test no longer tests the reset";
  EXPECT_TRUE(rec.position_after_W.head<2>().isApprox(rec.searched_position_W, 1e-12));
  const Eigen::Matrix2d P = filterCovarianceAt(r, rec.t_s);
  EXPECT_TRUE(P.isApprox(rec.searched_covariance_m2, 1e-12)) << "the reset covariance is the search's";
  EXPECT_LT(after, 3.0 * largestSigma(P) + 0.02);
  EXPECT_LT(after, 0.1 * 2.0 * std::sqrt(2.0));
  // From there on the recorded trajectory is the filter's from the searched position.
  std::size_t k = 0;
  while (r.trajectory[k].t_s < rec.t_s) ++k;
  EXPECT_TRUE(r.trajectory[k].T_W_B.translation().isApprox(rec.position_after_W, 1e-12));
}

TEST(InitialSearchSim, DeclinesOnAFlatWorldAndThenChangesNothing) {
  // Relief 0: the incline plane (and grass) only. A plane says nothing of position (§Observability).
  const Session session = simulateSession(2, 0.0);
  const PipelineResult searched = run(session, withError(1.0, 2.0));
  ASSERT_TRUE(searched.initial_search.has_value());
  const InitialSearchRecord& rec = *searched.initial_search;
  // Grass and the fit's noise leave some spurious curvature: the posterior is wide (uninformative) or, where
  // it is narrow by chance, many places match about as well (ambiguous). Either way: declined.
  std::cout << "flat world: " << rec.search.reason << "\n";
  EXPECT_FALSE(rec.search.accepted());
  EXPECT_TRUE(rec.search.status == InitialSearchStatus::Uninformative ||
              rec.search.status == InitialSearchStatus::Ambiguous)
      << rec.search.reason;
  EXPECT_GT(rec.search.sigma_m, 0.25) << "a plane cannot place the robot to decimetres";
  EXPECT_EQ(rec.position_before_W, rec.position_after_W);
  // Declined, the run is bit for bit the run without the search.
  expectSameTrajectory(searched, run(session, withError(1.0, 0.0)));
}

TEST(InitialSearchSim, OffOrNotNeededTheRunIsBitIdenticalToTheDefault) {
  const Session session = simulateSession(1, 3.0);
  const PipelineResult plain = run(session, PipelineSettings{});
  EXPECT_FALSE(plain.initial_search.has_value());
  // Radius 0 is off whatever the other knobs say.
  PipelineSettings off;
  off.init_search.window_m = 2.0;
  off.init_search.grid_m = 0.05;
  const PipelineResult off_run = run(session, off);
  EXPECT_FALSE(off_run.initial_search.has_value());
  expectSameTrajectory(plain, off_run);
  // No injected error: the start is known to 5 mm, which no terrain search beats; it runs and is not applied.
  const PipelineResult nominal = run(session, withError(0.0, 2.0));
  ASSERT_TRUE(nominal.initial_search.has_value());
  EXPECT_EQ(nominal.initial_search->search.status, InitialSearchStatus::NotNeeded)
      << nominal.initial_search->search.reason;
  expectSameTrajectory(plain, nominal);
  // Without the terrain constraint there is nothing to search: recorded, not run.
  PipelineSettings icp = withError(1.0, 2.0);
  icp.method = LocalizationMethod::IcpSlam;
  const PipelineResult icp_run = run(session, icp);
  ASSERT_TRUE(icp_run.initial_search.has_value());
  EXPECT_EQ(icp_run.initial_search->search.status, InitialSearchStatus::NoTerrain);
  icp.init_search.radius_m = 0.0;
  expectSameTrajectory(icp_run, run(session, icp));
}

TEST(InitialSearchSim, BadSearchSettingsAreErrors) {
  for (double bad : {-1.0, std::nan(""), 1e9}) {
    PipelineSettings s;
    s.init_search.radius_m = bad;
    const Status st = s.validate();
    ASSERT_FALSE(st) << bad;
    EXPECT_NE(st.message().find("init_search: radius_m"), std::string::npos) << st.message();
  }
}

}  // namespace
}  // namespace tilam

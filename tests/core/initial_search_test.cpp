// The initial-position search (docs/method.md §Initial-position search) against its oracles: analytic terrains
// whose attitude and derivatives are exact, a likelihood computed independently of the search's own code, and a
// surface model fitted to points of a known surface.
#include "tilam/core/localization/initial_search.h"

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam {
namespace {

// z(x, y) with its gradient and Hessian.
struct SurfacePoint {
  double z = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();
};
using Surface = std::function<SurfacePoint(double x, double y)>;

// A point robot on an analytic surface: pitch = -atan(grad . h), roll = atan(grad . l), exact Jacobian, a
// constant model sigma. Covers |x|, |y| <= extent.
class AnalyticSurfaceTerrain final : public TerrainModel {
 public:
  AnalyticSurfaceTerrain(Surface surface, double sigma_rad, double extent_m = 30.0)
      : surface_(std::move(surface)), sigma_(sigma_rad), extent_(extent_m) {}

  std::optional<TerrainPrediction> predict(const Eigen::Vector3d& p, double yaw) const override {
    if (std::abs(p.x()) > extent_ || std::abs(p.y()) > extent_) return std::nullopt;
    const SurfacePoint s = surface_(p.x(), p.y());
    const Eigen::Vector2d h(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
    const double gf = s.gradient.dot(h), gl = s.gradient.dot(l);
    TerrainPrediction out;
    out.has_height = true;
    out.attitude.yaw_rad = yaw;
    out.attitude.pitch_rad = -std::atan(gf);
    out.attitude.roll_rad = std::atan(gl);
    out.z_m = s.z;
    const Eigen::Vector2d dgf = s.hessian * h, dgl = s.hessian * l;
    out.jacobian(1, 0) = -dgf.x() / (1 + gf * gf);
    out.jacobian(1, 1) = -dgf.y() / (1 + gf * gf);
    out.jacobian(1, 3) = -gl / (1 + gf * gf);
    out.jacobian(2, 0) = dgl.x() / (1 + gl * gl);
    out.jacobian(2, 1) = dgl.y() / (1 + gl * gl);
    out.jacobian(2, 3) = -gf / (1 + gl * gl);
    out.jacobian(3, 0) = s.gradient.x();
    out.jacobian(3, 1) = s.gradient.y();
    out.sigma << 0.0, sigma_, sigma_, 0.01;
    return out;
  }
  std::string_view kind() const override { return "analytic"; }
  SurfacePoint at(double x, double y) const { return surface_(x, y); }

 private:
  Surface surface_;
  double sigma_;
  double extent_;
};

// Gaussian hills of different sizes on a 10 deg incline: a terrain with one best match.
SurfacePoint hills(double x, double y) {
  struct Hill {
    double cx, cy, a, s;
  };
  static const Hill kHills[] = {{1.0, 1.5, 0.35, 1.2},
                                {3.5, -1.2, -0.3, 1.0},
                                {-0.8, -1.0, 0.25, 0.9},
                                {5.0, 1.0, 0.4, 1.5},
                                {2.0, -3.0, 0.3, 1.3}};
  SurfacePoint p;
  const double tilt = std::tan(10.0 * M_PI / 180.0);
  p.z = tilt * y;
  p.gradient = Eigen::Vector2d(0.0, tilt);
  for (const Hill& k : kHills) {
    const Eigen::Vector2d d(x - k.cx, y - k.cy);
    const double e = k.a * std::exp(-d.squaredNorm() / (2 * k.s * k.s));
    p.z += e;
    p.gradient += -e * d / (k.s * k.s);
    p.hessian += e * (d * d.transpose() / std::pow(k.s, 4) - Eigen::Matrix2d::Identity() / (k.s * k.s));
  }
  return p;
}

// A constant slope: no information about position at all.
SurfacePoint incline(double x, double y) {
  SurfacePoint p;
  p.gradient = Eigen::Vector2d(0.05, 0.17);
  p.z = p.gradient.dot(Eigen::Vector2d(x, y));
  return p;
}

// Ripples of period 1 m in x and y: offsets a period apart match exactly as well.
SurfacePoint ripples(double x, double y) {
  const double k = 2 * M_PI / 1.0, a = 0.05;
  SurfacePoint p;
  p.z = a * (std::sin(k * x) + std::sin(k * y));
  p.gradient = Eigen::Vector2d(a * k * std::cos(k * x), a * k * std::cos(k * y));
  p.hessian << -a * k * k * std::sin(k * x), 0.0, 0.0, -a * k * k * std::sin(k * y);
  return p;
}

// The robot's true path: from `from`, heading yaw, a place every `step` metres; the dead-reckoned places are the
// truth minus `offset` (the initial error, the opposite sign: the search's offset maps dead reckoning to truth).
// Attitudes from the model at the truth, plus white noise of `noise_rad` when > 0.
std::vector<InitialSearchPlace> placesOnPath(const TerrainModel& model, const Eigen::Vector2d& from, double yaw,
                                             int count, double step, const Eigen::Vector2d& offset, double noise_rad,
                                             unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_rad > 0.0 ? noise_rad : 1.0);
  std::vector<InitialSearchPlace> places;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d truth = from + k * step * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    const std::optional<TerrainPrediction> p = model.predict(Eigen::Vector3d(truth.x(), truth.y(), 0.0), yaw);
    EXPECT_TRUE(p.has_value());
    InitialSearchPlace place;
    place.position_W << truth - offset, 0.0;
    place.yaw_rad = yaw;
    place.pitch_rad = p->attitude.pitch_rad + (noise_rad > 0.0 ? noise(rng) : 0.0);
    place.roll_rad = p->attitude.roll_rad + (noise_rad > 0.0 ? noise(rng) : 0.0);
    if (noise_rad > 0.0) place.attitude_covariance = Eigen::Matrix2d::Identity() * noise_rad * noise_rad;
    places.push_back(place);
  }
  return places;
}

InitialSearchSettings searchSettings(double radius) {
  InitialSearchSettings s;
  s.radius_m = radius;
  return s;
}

InitialSearchResult search(const std::vector<InitialSearchPlace>& places, const TerrainModel& model,
                           const InitialSearchSettings& settings, const EkfSettings& ekf = {}) {
  Result<InitialSearchResult> r = searchInitialOffset(places, model, ekf, settings);
  EXPECT_TRUE(r) << r.message();
  return r ? *r : InitialSearchResult{};
}

// The log-likelihood written out from the model's predictions alone (no PoseEkf, no search code): the oracle.
double independentLogLikelihood(const std::vector<InitialSearchPlace>& places, const TerrainModel& model,
                                const Eigen::Vector2d& d, const EkfSettings& ekf) {
  double ll = 0.0;
  for (const InitialSearchPlace& p : places) {
    const auto pred =
        model.predict(Eigen::Vector3d(p.position_W.x() + d.x(), p.position_W.y() + d.y(), 0.0), p.yaw_rad);
    if (!pred) return -std::numeric_limits<double>::infinity();
    const Eigen::Vector2d r(p.pitch_rad - pred->attitude.pitch_rad, p.roll_rad - pred->attitude.roll_rad);
    const double f2 = ekf.terrain_min_angle_sigma_rad * ekf.terrain_min_angle_sigma_rad;
    Eigen::Matrix2d S = p.attitude_covariance;
    S(0, 0) += pred->sigma[1] * pred->sigma[1] + f2;
    S(1, 1) += pred->sigma[2] * pred->sigma[2] + f2;
    ll -= 0.5 * (r.dot(S.inverse() * r) + std::log(S.determinant()));
  }
  return ll;
}

TEST(InitialSearch, RecoversTheOffsetOnHillsToAFractionOfTheGridNoiseFree) {
  const AnalyticSurfaceTerrain model(hills, 0.002);
  const Eigen::Vector2d truth_offset(0.73, -0.61);  // about 1 m: the Table 3 row the EKF cannot remove
  const auto places = placesOnPath(model, {0.0, 0.0}, 0.2, 9, 0.5, truth_offset, 0.0, 1);
  const InitialSearchResult r = search(places, model, searchSettings(1.5));
  ASSERT_TRUE(r.accepted()) << r.reason;
  // Noise-free, the likelihood peaks at the truth and Gauss-Newton lands on it: far below the 0.1 m grid.
  EXPECT_LT((r.offset_m - truth_offset).norm(), 0.01) << r.offset_m.transpose();
  EXPECT_GT(r.log_likelihood_margin, 4.6);
  EXPECT_EQ(r.peaks, 1);
  EXPECT_EQ(r.places, 9u);
  // The disc of radius 1.5 m on a 0.1 m grid: about pi * 15^2 cells.
  EXPECT_NEAR(static_cast<double>(r.hypotheses), M_PI * 225.0, 0.05 * M_PI * 225.0);
  EXPECT_EQ(r.covered, r.hypotheses);
}

TEST(InitialSearch, WithAttitudeNoiseTheOffsetIsWithinThreeSigmaOfTheTruth) {
  const AnalyticSurfaceTerrain model(hills, 0.002);
  int accepted = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> angle(-M_PI, M_PI);
    const double a = angle(rng);
    const Eigen::Vector2d truth_offset = 1.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
    const auto places = placesOnPath(model, {0.0, 0.0}, 0.2, 9, 0.5, truth_offset, 0.0035, seed);
    const InitialSearchResult r = search(places, model, searchSettings(1.5));
    if (!r.accepted()) continue;  // declining is allowed; a wrong acceptance is not
    ++accepted;
    // The error against the posterior: Mahalanobis distance below chi2(2) 99.9 % (13.8).
    const Eigen::Vector2d e = r.offset_m - truth_offset;
    EXPECT_LT(e.dot(r.covariance_m2.inverse() * e), 13.8) << "seed " << seed << " error " << e.transpose();
    EXPECT_LT(e.norm(), 3.0 * r.sigma_m + 0.01) << "seed " << seed;
  }
  EXPECT_GE(accepted, 8) << "the hills are informative: most searches must accept";
}

TEST(InitialSearch, GridBestCellIsTheArgmaxOfAnIndependentLikelihood) {
  const AnalyticSurfaceTerrain model(hills, 0.003);
  const auto places = placesOnPath(model, {0.5, -0.5}, -0.4, 8, 0.5, {-0.4, 0.9}, 0.004, 7);
  EkfSettings ekf;
  InitialSearchSettings settings = searchSettings(1.2);
  settings.grid_m = 0.1;
  // The brute-force argmax over the same grid, from the oracle.
  const int n = 12;
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Vector2d argmax = Eigen::Vector2d::Zero();
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const Eigen::Vector2d d(0.1 * i, 0.1 * j);
      if (d.norm() > 1.2 + 1e-9) continue;
      const double ll = independentLogLikelihood(places, model, d, ekf);
      // The search's exposed likelihood is the oracle's, to rounding.
      const std::optional<double> mine = initialSearchLogLikelihood(places, model, d, ekf);
      ASSERT_TRUE(mine.has_value());
      EXPECT_NEAR(*mine, ll, 1e-9 * std::max(1.0, std::abs(ll)));
      if (ll > best) {
        best = ll;
        argmax = d;
      }
    }
  const InitialSearchResult r = search(places, model, settings, ekf);
  // The refinement starts at the grid's best cell and stays within 1.5 cells of it, improving on it.
  EXPECT_LE((r.offset_m - argmax).norm(), 0.15 + 1e-9) << r.offset_m.transpose() << " vs " << argmax.transpose();
  EXPECT_GE(r.best_log_likelihood, best - 1e-9);
  // ... and no grid cell beats the refined optimum (it is the maximum, not just a better cell).
  EXPECT_NEAR(r.best_log_likelihood, independentLogLikelihood(places, model, r.offset_m, ekf), 1e-9 * std::abs(best));
}

TEST(InitialSearch, AConstantSlopeIsUninformativeAndDeclined) {
  const AnalyticSurfaceTerrain model(incline, 0.002);
  const auto places = placesOnPath(model, {0.0, 0.0}, 0.3, 9, 0.5, {0.8, 0.5}, 0.0035, 3);
  const InitialSearchResult r = search(places, model, searchSettings(1.5));
  EXPECT_EQ(r.status, InitialSearchStatus::Uninformative) << r.reason;
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason.find("terrain uninformative (flat)"), std::string::npos) << r.reason;
  EXPECT_FALSE(r.sigma_m < 0.3) << r.sigma_m;
}

TEST(InitialSearch, PeriodicTerrainIsAmbiguousAndDeclined) {
  const AnalyticSurfaceTerrain model(ripples, 0.002);
  // Places 0.37 m apart along a diagonal; offsets a period (1 m) apart in x or y match equally well.
  const auto places = placesOnPath(model, {0.1, 0.2}, 0.6, 10, 0.37, {0.2, -0.1}, 0.0, 5);
  const InitialSearchResult r = search(places, model, searchSettings(1.5));
  EXPECT_EQ(r.status, InitialSearchStatus::Ambiguous) << r.reason;
  EXPECT_GE(r.peaks, 3) << r.reason;  // the truth and its copies at +-1 m (those inside the disc)
  EXPECT_NE(r.reason.find("ambiguous: "), std::string::npos) << r.reason;
  EXPECT_LT(r.log_likelihood_margin, 1e-6);  // an exact copy: no margin at all
}

TEST(InitialSearch, TooFewPlacesAndUncoveredTerrainAreDeclined) {
  const AnalyticSurfaceTerrain model(hills, 0.002);
  auto places = placesOnPath(model, {0.0, 0.0}, 0.0, 2, 0.5, {0.3, 0.3}, 0.0, 1);
  EXPECT_EQ(search(places, model, searchSettings(1.0)).status, InitialSearchStatus::TooFewPlaces);
  const AnalyticSurfaceTerrain small(hills, 0.002, 3.0);
  places = placesOnPath(model, {0.0, 0.0}, 0.0, 9, 0.5, {0.0, 0.0}, 0.0, 1);
  for (InitialSearchPlace& p : places) p.position_W.x() += 10.0;  // all off the small model
  EXPECT_EQ(search(places, small, searchSettings(1.0)).status, InitialSearchStatus::NotCovered);
}

TEST(InitialSearch, RecoversTheOffsetOnAFittedSurfaceModel) {
  // A surface model fitted to points of the hills: the model, not the analytic surface, is the terrain the search
  // sees, so the attitudes "measured" are the model's at the truth, and the offset must come back to well below
  // the model's 0.5 m cell.
  PointCloud cloud;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-9.0, 9.0);
  for (int k = 0; k < 40000; ++k) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, hills(x, y).z);
  }
  const Result<SurfaceTerrainModel> model =
      SurfaceTerrainModel::build(cloud, RobotGeometry{}, SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const Eigen::Vector2d truth_offset(-0.66, 0.74);
  const auto places = placesOnPath(*model, {-1.0, 0.0}, 0.15, 9, 0.5, truth_offset, 0.0, 2);
  InitialSearchSettings settings = searchSettings(1.5);
  settings.grid_m = 0.1;
  const InitialSearchResult r = search(places, *model, settings);
  ASSERT_TRUE(r.accepted()) << r.reason;
  EXPECT_LT((r.offset_m - truth_offset).norm(), 0.05) << r.offset_m.transpose();
}

TEST(InitialSearch, BadSettingsAreErrorsNamingTheField) {
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 1e6}) {
    InitialSearchSettings s;
    s.radius_m = bad;
    const Status st = s.validate();
    ASSERT_FALSE(st) << bad;
    EXPECT_NE(st.message().find("radius_m"), std::string::npos) << st.message();
  }
  InitialSearchSettings s = searchSettings(1.0);
  s.grid_m = 0.0;
  EXPECT_FALSE(s.validate());
  s = searchSettings(10.0);
  s.grid_m = 0.001;  // 20001^2 hypotheses
  EXPECT_FALSE(s.validate());
  // Off (radius 0) is valid settings but not a search.
  EXPECT_TRUE(InitialSearchSettings{}.validate());
  const AnalyticSurfaceTerrain model(hills, 0.002);
  const auto places = placesOnPath(model, {0.0, 0.0}, 0.0, 9, 0.5, {0.3, 0.3}, 0.0, 1);
  EXPECT_FALSE(searchInitialOffset(places, model, EkfSettings{}, InitialSearchSettings{}));
  auto broken = places;
  broken[3].pitch_rad = std::numeric_limits<double>::quiet_NaN();
  const Result<InitialSearchResult> r = searchInitialOffset(broken, model, EkfSettings{}, searchSettings(1.0));
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("place 3"), std::string::npos) << r.message();
}

TEST(InitialSearch, ResetPositionReplacesThePositionBlockOnly) {
  Vector6d s0;
  s0 << 1, 2, 3, 0.1, 0.02, -0.03;
  Matrix6d P0 = Matrix6d::Identity() * 0.01;
  P0(0, 4) = P0(4, 0) = 0.001;
  PoseEkf ekf(s0, P0, EkfSettings{});
  ekf.predict(0.1, Eigen::Vector3d(0.01, 0.0, 0.02), 0.1);
  const EkfState before = ekf.state();
  const EkfCovariance P_before = ekf.covariance();
  Eigen::Matrix3d C;
  C << 0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.0001;
  ekf.resetPosition(Eigen::Vector3d(4, 5, 6), C);
  EXPECT_EQ(ekf.state().head<3>(), Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(ekf.state().tail<7>(), before.tail<7>());
  const EkfCovariance& P = ekf.covariance();
  EXPECT_EQ(Eigen::Matrix3d(P.topLeftCorner(3, 3)), C);
  EXPECT_TRUE(P.block(0, 3, 3, 7).isZero(0.0));
  EXPECT_TRUE(P.block(3, 0, 7, 3).isZero(0.0));
  EXPECT_TRUE(P.bottomRightCorner(7, 7) == P_before.bottomRightCorner(7, 7));
  EXPECT_THROW(ekf.resetPosition(Eigen::Vector3d::Zero(), -C), std::invalid_argument);
}

}  // namespace
}  // namespace tilam

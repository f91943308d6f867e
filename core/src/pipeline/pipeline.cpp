#include "tilam/core/pipeline/pipeline.h"

#include "tilam/core/localization/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "../settings_check.h"
#include "map_util.h"
#include "tilam/core/format.h"
#include "tilam/core/registration/voxel_grid.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace tilam {
namespace {

// The 1-sigma of a 2 x 2 covariance along its least certain axis.
double largestSigma(const Eigen::Matrix2d& covariance) {
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance).eigenvalues().maxCoeff());
}

using core_detail::requirePositive;
using core_detail::selectLabel;

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

// The encoder speed at t: linear between samples, 0 outside the log.
class SpeedLog {
 public:
  void push_back(const OdometrySample& sample) { samples_.push_back(sample); }
  bool empty() const { return samples_.empty(); }
  double lastTime() const { return samples_.back().t_s; }
  double at(double t) const {
    if (samples_.empty() || t < samples_.front().t_s || t > samples_.back().t_s) return 0.0;
    auto it = std::lower_bound(samples_.begin(), samples_.end(), t,
                               [](const OdometrySample& s, double value) { return s.t_s < value; });
    if (it == samples_.begin()) return it->speed_m_s;
    const OdometrySample& b = *it;
    const OdometrySample& a = *std::prev(it);
    const double span = b.t_s - a.t_s;
    const double u = span > 0.0 ? (t - a.t_s) / span : 1.0;
    return a.speed_m_s + u * (b.speed_m_s - a.speed_m_s);
  }

 private:
  std::vector<OdometrySample> samples_;
};

}  // namespace

const char* toString(LocalizationMethod method) {
  switch (method) {
    case LocalizationMethod::Tilam:
      return "tilam";
    case LocalizationMethod::IcpSlam:
      return "icp-slam";
    case LocalizationMethod::Odometry:
      return "odometry";
  }
  return "?";
}

const char* toString(TerrainModelKind kind) { return kind == TerrainModelKind::Surface ? "surface" : "paper"; }

Status fromString(std::string_view text, LocalizationMethod& out) {
  for (LocalizationMethod m : {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam, LocalizationMethod::Odometry}) {
    if (text == toString(m)) {
      out = m;
      return Status::ok();
    }
  }
  return Error("unknown method '" + std::string(text) + "'; valid methods: tilam, icp-slam, odometry");
}

Status fromString(std::string_view text, TerrainModelKind& out) {
  for (TerrainModelKind k : {TerrainModelKind::Surface, TerrainModelKind::Paper}) {
    if (text == toString(k)) {
      out = k;
      return Status::ok();
    }
  }
  return Error("unknown terrain model '" + std::string(text) + "'; valid models: surface, paper");
}

Status PipelineSettings::validate() const {
  TILAM_RETURN_IF_ERROR(requirePositive("tilam_spacing_m", tilam_spacing_m));
  TILAM_RETURN_IF_ERROR(requirePositive("icp_slam_spacing_m", icp_slam_spacing_m));
  if (!(scan_spacing_tolerance >= 0.0 && scan_spacing_tolerance < 1.0))
    return Error("scan_spacing_tolerance must be in [0, 1), is " + std::to_string(scan_spacing_tolerance));
  if (!initial_position_error_m.allFinite()) return Error("initial_position_error_m must be finite");
  TILAM_RETURN_IF_ERROR(requirePositive("initial_position_sigma_m", initial_position_sigma_m));
  TILAM_RETURN_IF_ERROR(requirePositive("initial_attitude_sigma_rad", initial_attitude_sigma_rad));
  TILAM_RETURN_IF_ERROR(requirePositive("map_voxel_m", map_voxel_m));
  TILAM_RETURN_IF_ERROR(requirePositive("terrain_radius_m", terrain_radius_m));
  TILAM_RETURN_IF_ERROR(requirePositive("terrain_voxel_m", terrain_voxel_m));
  TILAM_RETURN_IF_ERROR(requirePositive("registration_target_margin_m", registration_target_margin_m));
  if (Status s = ground.validate(); !s) return s.error().withContext("ground");
  if (Status s = surface.validate(); !s) return s.error().withContext("surface terrain");
  if (Status s = paper.validate(); !s) return s.error().withContext("paper terrain");
  if (Status s = ekf.validate(); !s) return s.error().withContext("ekf");
  if (Status s = init_search.validate(); !s) return s.error().withContext("init_search");
  if (Status s = registration.validate(); !s) return s.error().withContext("registration");
  return Status::ok();
}

const TerrainModel& TerrainSnapshot::model() const {
  if (surface) return *surface;
  if (paper) return *paper;
  throw std::logic_error("TerrainSnapshot without a model");
}

std::optional<Matrix6d> stateCovarianceFromRegistration(const RegistrationResult& r, const Eigen::Isometry3d& T_B_L) {
  if (r.num_inliers < kMinRegistrationInliers) return std::nullopt;
  const Eigen::FullPivLU<Matrix6d> lu(r.information);
  if (!lu.isInvertible()) return std::nullopt;
  const double scale = r.final_cost / static_cast<double>(r.num_inliers - 6);
  const Matrix6d cov_delta = scale * lu.inverse();

  // T_W_B = T_W_L Exp(delta) T_L_B with delta = (omega, v) about L's axes: the base origin moves by
  // R_W_L (v + omega x t_L_B), the base turns by R_B_L omega about its own axes, which changes the Euler angles
  // by E R_B_L omega (rotation.h).
  const Eigen::Isometry3d T_W_L = r.T_target_source;
  const Eigen::Isometry3d T_W_B = T_W_L * T_B_L.inverse();
  const Eigen::Vector3d t_L_B = T_B_L.inverse().translation();
  const Eigen::Matrix3d R_W_L = T_W_L.linear();
  const EulerZYX e = eulerFromRotation(T_W_B.linear());
  Matrix6d J = Matrix6d::Zero();
  J.block<3, 3>(0, 0) = -R_W_L * skew(t_L_B);
  J.block<3, 3>(0, 3) = R_W_L;
  J.block<3, 3>(3, 0) = eulerRatesFromBodyRates(e) * T_B_L.linear();
  Matrix6d cov = J * cov_delta * J.transpose();
  cov = 0.5 * (cov + cov.transpose());
  if (!cov.allFinite()) return std::nullopt;
  return cov;
}

struct OnlinePipeline::Impl {
  SessionManifest manifest;
  PipelineSettings settings;
  LocalizationMethod method = LocalizationMethod::Tilam;
  bool uses_icp = false;
  bool uses_terrain = false;
  double min_spacing = 0.0;
  Eigen::Isometry3d T_B_L = Eigen::Isometry3d::Identity();

  SpeedLog speed;
  std::deque<ImuSample> imu_waiting;  // until the odometry reaches their time
  struct PendingScan {
    ScanRecord record;
    Scan scan;
    bool requested = false;  // requestScan() asked for it
  };
  std::deque<PendingScan> scans_waiting;  // in time order, until the IMU reaches the end of their sweep
  bool scan_requested = false;            // for the next addScan
  // The newest processed scan, kept for mergeLatest(): its points, outcome, EKF pose and ground split (empty
  // for a skipped scan, whose split is left until a merge needs it).
  struct ProcessedScan {
    Scan scan;
    std::size_t outcome = 0;
    Eigen::Isometry3d T_W_B_prior = Eigen::Isometry3d::Identity();
    std::vector<PointLabel> labels;
  };
  std::optional<ProcessedScan> newest;
  double last_scan_t_s = -std::numeric_limits<double>::infinity();

  std::optional<PoseEkf> ekf;
  std::optional<ImuSample> last_imu;
  /// The filter's record for the smoother (settings.smooth only): the prediction of the tick being processed,
  /// completed by record().
  std::vector<FilterStep> filter_steps;
  FilterStep tick;
  VoxelMap map_ground;
  VoxelMap map_non_ground;
  /// The ICP target source: non-ground points reduced as registration reduces them (raw when voxel_size_m = 0).
  std::optional<VoxelMap> target_voxels;
  PointCloud target_raw;
  const TerrainModel* terrain = nullptr;
  double distance_since_scan_m = 0.0;
  bool any_scan_used = false;
  /// The initial-position search's window (settings.init_search): a dead-reckoning copy of the filter (encoders
  /// and IMU only, no terrain) from the first terrain model on, and the places where the filter would take its
  /// terrain constraints, with the attitude there.
  struct SearchWindow {
    PoseEkf shadow;
    std::shared_ptr<const TerrainModel> model;
    double cell_m = 0.0;  // the model's cell (surface), the grid's upper bound
    Eigen::Matrix2d start_xy_covariance = Eigen::Matrix2d::Zero();
    std::vector<InitialSearchPlace> places;
    std::optional<Eigen::Vector2d> last_place_xy;
    double travel_m = 0.0;
  };
  std::optional<SearchWindow> search_window;
  Eigen::Matrix2d initial_xy_covariance = Eigen::Matrix2d::Zero();  // the search's prior (P0)
  PointCloud latest_scan_W;

  PipelineResult result;
  IntervalOutcome interval;
  double interval_ekf_s = 0.0;
  bool finished = false;
  std::optional<Error> failed;

  Impl(const SessionManifest& m, const PipelineSettings& s)
      : manifest(m), settings(s), map_ground(s.map_voxel_m), map_non_ground(s.map_voxel_m) {
    method = settings.method;
    uses_icp = method != LocalizationMethod::Odometry;
    uses_terrain = method == LocalizationMethod::Tilam && settings.terrain_update;
    const double spacing = method == LocalizationMethod::Tilam ? settings.tilam_spacing_m : settings.icp_slam_spacing_m;
    min_spacing = (1.0 - settings.scan_spacing_tolerance) * spacing;
    T_B_L = manifest.robot.T_B_L;
    if (settings.registration.voxel_size_m > 0.0) target_voxels.emplace(settings.registration.voxel_size_m);
    result.settings = settings;
  }

  double scanEnd(const ScanRecord& r) const { return r.t_s + r.duration_s; }

  // The ICP target near `position_W`: every non-ground voxel within the laser's range plus the margin.
  PointCloud targetNear(const Eigen::Vector3d& position_W) const {
    const double radius = manifest.laser.range_max_m + settings.registration_target_margin_m;
    if (target_voxels) return target_voxels->cloudNear(position_W.head<2>(), radius);
    PointCloud near;
    for (const Eigen::Vector3d& p : target_raw.points)
      if ((p.head<2>() - position_W.head<2>()).squaredNorm() <= radius * radius) near.points.push_back(p);
    return near;
  }

  // Adds a scan in W (labels, lines set) to the global map and the ICP target.
  void addToMap(const PointCloud& scan_W, const std::vector<PointLabel>& labels) {
    map_ground.add(selectLabel(scan_W, labels, PointLabel::Ground, true));
    const PointCloud non_ground = selectLabel(scan_W, labels, PointLabel::NonGround, true);
    map_non_ground.add(non_ground);
    if (target_voxels) {
      PointCloud bare;
      bare.points = non_ground.points;
      target_voxels->add(bare);
    } else {
      target_raw.points.insert(target_raw.points.end(), non_ground.points.begin(), non_ground.points.end());
    }
  }

  PointCloud mapCloud() const {
    PointCloud out = map_ground.cloud();
    const PointCloud non_ground = map_non_ground.cloud();
    const bool intensity = (out.empty() || out.hasIntensity()) && (non_ground.empty() || non_ground.hasIntensity());
    out.points.insert(out.points.end(), non_ground.points.begin(), non_ground.points.end());
    out.intensity.insert(out.intensity.end(), non_ground.intensity.begin(), non_ground.intensity.end());
    out.line.insert(out.line.end(), non_ground.line.begin(), non_ground.line.end());
    out.label.insert(out.label.end(), non_ground.label.begin(), non_ground.label.end());
    if (!intensity) out.intensity.clear();
    return out;
  }

  // Ground separation of a scan in W at its EKF pose (eq. 4-5 need z up).
  Result<std::vector<PointLabel>> classify(const Scan& scan, const Eigen::Isometry3d& T_W_B_prior) const {
    const Eigen::Isometry3d T_W_L_prior = T_W_B_prior * T_B_L;
    const PointCloud prior_W = transformed(scan.cloud_L, T_W_L_prior);
    return classifyGround(prior_W, T_W_L_prior.translation(), T_W_B_prior.translation(), settings.ground);
  }

  // The ICP of a scan's non-ground points against the map near its EKF pose, from that pose.
  Result<RegistrationResult> registerScan(const Scan& scan, const std::vector<PointLabel>& labels,
                                          const Eigen::Isometry3d& T_W_B_prior, const std::string& where) const {
    const PointCloud source_L = selectLabel(scan.cloud_L, labels, PointLabel::NonGround);
    Result<RegistrationTarget> target =
        RegistrationTarget::prepare(targetNear(T_W_B_prior.translation()), settings.registration);
    if (!target) return target.error().withContext(where + ": map");
    Result<RegistrationResult> reg = registerClouds(*target, source_L, T_W_B_prior * T_B_L, settings.registration);
    if (!reg) return reg.error().withContext(where + ": registration");
    return reg;
  }

  Status processScan(PendingScan& pending) {
    const ScanRecord& record = pending.record;
    const Scan& scan = pending.scan;
    ScanOutcome out;
    out.scan_index = record.index;
    out.t_s = record.t_s;
    out.num_points = scan.cloud_L.size();
    out.odometry_distance_m = distance_since_scan_m;
    out.requested = pending.requested;
    out.used = !any_scan_used || distance_since_scan_m >= min_spacing || pending.requested;
    if (!out.used) {
      newest = ProcessedScan{std::move(pending.scan), result.scans.size(), ekf->pose(), {}};
      result.scans.push_back(std::move(out));
      return Status::ok();
    }
    const std::string where = "scan " + std::to_string(out.scan_index);
    const bool first_scan = !any_scan_used;
    // The search's window ends at the next used scan at the latest: ICP then starts from the searched pose.
    if (search_window) TILAM_RETURN_IF_ERROR(runInitialSearch(last_imu ? last_imu->t_s : record.t_s));
    any_scan_used = true;
    distance_since_scan_m = 0.0;
    // The first scan defines W: it stands at the origin with the EKF's attitude (the IMU averaged over the
    // sweep), whatever position error the EKF's state was given.
    if (first_scan) {
      Vector6d start = ekf->poseState();
      start.head<3>().setZero();
      out.T_W_B_prior = poseFromState(start);
    } else {
      out.T_W_B_prior = ekf->pose();
    }

    auto t0 = Clock::now();
    Result<std::vector<PointLabel>> labels = classify(scan, out.T_W_B_prior);
    if (!labels) return labels.error().withContext(where + ": ground separation");
    out.ground_s = secondsSince(t0);
    for (PointLabel l : *labels) (l == PointLabel::Ground ? out.num_ground : out.num_non_ground) += 1;
    if (scan.cloud_L.hasLabel()) out.ground_score = scoreGround(*labels, scan.cloud_L.label);

    // ICP of the non-ground points against the map near the scan, from the EKF pose.
    Eigen::Isometry3d T_W_B = out.T_W_B_prior;
    if (first_scan || !uses_icp) {
      out.merged = true;
    } else {
      t0 = Clock::now();
      Result<RegistrationResult> reg = registerScan(scan, *labels, out.T_W_B_prior, where);
      out.registration_s = secondsSince(t0);
      if (!reg) return reg.error();
      out.registration = *reg;
      if (reg->accepted) {
        const std::optional<Matrix6d> cov = stateCovarianceFromRegistration(*reg, T_B_L);
        if (cov) {
          ekf->updatePose(reg->T_target_source * T_B_L.inverse(), *cov);
          T_W_B = ekf->pose();
          out.merged = true;
        } else {
          out.registration->accepted = false;
          out.registration->rejection_reason = "singular information matrix";
        }
      }
    }
    out.T_W_B = T_W_B;

    // The scan in W at its final pose, for the map and the terrain model (its time goes to the first of them).
    t0 = Clock::now();
    PointCloud scan_W = transformed(scan.cloud_L, T_W_B * T_B_L);
    scan_W.label = *labels;
    scan_W.line.assign(scan_W.size(), out.scan_index);
    const double transform_s = secondsSince(t0);

    if (out.merged) {
      t0 = Clock::now();
      addToMap(scan_W, *labels);
      out.map_s = transform_s + secondsSince(t0);
    }

    // The next interval's terrain model: this scan's ground points at the corrected pose.
    if (uses_terrain) {
      t0 = Clock::now();
      PointCloud near_W;
      const Eigen::Vector2d centre = T_W_B.translation().head<2>();
      for (std::size_t i = 0; i < scan_W.size(); ++i) {
        const Eigen::Vector3d& p = scan_W.points[i];
        if ((*labels)[i] == PointLabel::Ground && (p.head<2>() - centre).norm() <= settings.terrain_radius_m)
          near_W.points.push_back(p);
      }
      const PointCloud ground_W = near_W.empty() ? near_W : voxelDownsample(near_W, settings.terrain_voxel_m);
      TerrainSnapshot snapshot;
      snapshot.scan_index = out.scan_index;
      if (settings.terrain == TerrainModelKind::Surface) {
        Result<SurfaceTerrainModel> model = SurfaceTerrainModel::build(ground_W, manifest.robot, settings.surface);
        if (!model) return model.error().withContext(where + ": terrain model");
        snapshot.surface = std::make_shared<const SurfaceTerrainModel>(std::move(model).value());
      } else {
        Result<PaperTerrainModel> model =
            PaperTerrainModel::build(ground_W, manifest.planned_path_W, manifest.robot, settings.paper);
        if (!model) return model.error().withContext(where + ": paper terrain model");
        snapshot.paper = std::make_shared<const PaperTerrainModel>(std::move(model).value());
      }
      snapshot.build_s = (out.merged ? 0.0 : transform_s) + secondsSince(t0);
      result.terrain_models.push_back(std::move(snapshot));
      terrain = &result.terrain_models.back().model();
      ekf->beginTerrainModel(T_W_B.translation());
      if (first_scan && settings.init_search.enabled()) openSearchWindow(result.terrain_models.back());
    } else if (first_scan && settings.init_search.enabled()) {
      InitialSearchRecord none;
      none.search.status = InitialSearchStatus::NoTerrain;
      none.search.reason = std::string("not run: no terrain model (method ") + toString(method) +
                           (settings.terrain_update ? "" : ", --no-terrain-update") + ")";
      none.t_s = record.t_s;
      none.position_before_W = none.position_after_W = ekf->state().head<3>();
      result.initial_search = none;
    }
    latest_scan_W = std::move(scan_W);
    newest = ProcessedScan{std::move(pending.scan), result.scans.size(), out.T_W_B_prior, std::move(labels).value()};
    result.scans.push_back(std::move(out));
    return Status::ok();
  }

  void openSearchWindow(const TerrainSnapshot& snapshot) {
    std::shared_ptr<const TerrainModel> model;
    double cell_m = settings.paper.step_m;
    if (snapshot.surface) {
      model = snapshot.surface;
      cell_m = snapshot.surface->grid().cell_size_m;
    } else {
      model = snapshot.paper;
    }
    search_window = SearchWindow{*ekf, std::move(model), cell_m, ekf->covariance().topLeftCorner<2, 2>(), {}, {}, 0.0};
  }

  // One tick of the search's window: the dead-reckoning copy follows the filter's prediction and IMU attitude,
  // and a place is noted at the first tick and then every terrain_update_spacing_m of travel.
  void advanceSearchWindow(double v, const Eigen::Vector3d& rate, double dt, const EulerZYX& attitude) {
    SearchWindow& w = *search_window;
    w.shadow.predict(v, rate, dt);
    w.shadow.updateAttitude(attitude);
    w.travel_m += std::abs(v) * dt;
    const EkfState& s = w.shadow.state();
    const Eigen::Vector2d xy = s.head<2>();
    if (w.last_place_xy && (xy - *w.last_place_xy).norm() < settings.ekf.terrain_update_spacing_m) return;
    InitialSearchPlace place;
    place.position_W = s.head<3>();
    place.yaw_rad = s[kStateYaw];
    place.pitch_rad = s[kStatePitch];
    place.roll_rad = s[kStateRoll];
    place.attitude_covariance = w.shadow.covariance().block<2, 2>(kStatePitch, kStatePitch);
    w.places.push_back(place);
    w.last_place_xy = xy;
  }

  // Ends the window: searches, and when accepted moves the filter to the searched position (the dead-reckoned
  // end of the window plus the offset) with the search's posterior plus the dead reckoning's drift over the
  // window, and the height of the model there -- unless the filter already agrees and is as certain (confirmed).
  // Declined or confirmed, the filter is left exactly as it was (docs/method.md §Initial-position search).
  Status runInitialSearch(double t_s) {
    SearchWindow w = std::move(*search_window);
    search_window.reset();
    InitialSearchSettings s = settings.init_search;
    if (w.cell_m > 0.0) s.grid_m = std::min(s.grid_m, w.cell_m);
    // The prior: the filter's initial horizontal sigma (the largest axis).
    const double prior_sigma = largestSigma(initial_xy_covariance);
    Result<InitialSearchResult> found = searchInitialOffset(w.places, *w.model, ekf->settings(), s, prior_sigma);
    if (!found) return found.error();
    InitialSearchRecord rec;
    rec.search = *found;
    rec.t_s = t_s;
    rec.window_m = w.travel_m;
    rec.position_before_W = ekf->state().head<3>();
    if (found->accepted()) {
      const Eigen::Vector2d xy = w.shadow.state().head<2>() + found->offset_m;
      Eigen::Matrix2d drift = w.shadow.covariance().topLeftCorner<2, 2>() - w.start_xy_covariance;
      drift = 0.5 * (drift + drift.transpose());
      Eigen::Matrix2d C_xy = found->covariance_m2 + drift;
      if (Eigen::LLT<Eigen::Matrix2d>(C_xy).info() != Eigen::Success)
        C_xy = found->covariance_m2 + drift.diagonal().cwiseMax(0.0).asDiagonal().toDenseMatrix();
      rec.searched_position_W = xy;
      rec.searched_covariance_m2 = C_xy;
      double z = ekf->state()[kStateZ];
      double var_z = ekf->covariance()(kStateZ, kStateZ);
      const std::optional<TerrainPrediction> p =
          w.model->predict(Eigen::Vector3d(xy.x(), xy.y(), z), ekf->state()[kStateYaw]);
      if (p && p->has_height) {
        const double floor = ekf->settings().terrain_min_height_sigma_m;
        z = p->z_m;
        var_z = p->sigma[3] * p->sigma[3] + floor * floor;
      }
      // The filter may have found the place itself (its terrain constraints pull towards the nearest match): where
      // its position agrees with the search's (chi-square of the gap under both covariances, 2 degrees of
      // freedom, 99.9 %) and it is at least as certain, it keeps its own estimate, which has used the same
      // measurements and its prior besides. Otherwise the search wins: a filter that is less certain (its
      // covariance still holds the initial error) or that disagrees while certain (a false lock).
      constexpr double kAgreementChi2 = 13.82;
      const Eigen::Vector2d gap = xy - ekf->state().head<2>();
      const Eigen::Matrix2d P_xy = ekf->covariance().topLeftCorner<2, 2>();
      const double d2 = gap.dot((C_xy + P_xy).ldlt().solve(gap));
      const double filter_sigma = largestSigma(P_xy), search_sigma = largestSigma(C_xy);
      if (d2 <= kAgreementChi2 && filter_sigma <= search_sigma) {
        rec.search.status = InitialSearchStatus::Confirmed;
        rec.search.reason = "confirmed: " + rec.search.reason + "; the filter agrees (Mahalanobis^2 " +
                            formatFixed(d2, 2) + ") at 1 sigma " + formatFixed(filter_sigma, 3) +
                            " <= " + formatFixed(search_sigma, 3) + " m and is kept";
      } else {
        Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
        C.topLeftCorner<2, 2>() = C_xy;
        C(2, 2) = var_z;
        ekf->resetPosition(Eigen::Vector3d(xy.x(), xy.y(), z), C);
        rec.search.reason += "; the filter was " + formatFixed(gap.norm(), 3) + " m off (Mahalanobis^2 " +
                             formatFixed(d2, 1) + ") and is reset";
      }
    }
    rec.position_after_W = ekf->state().head<3>();
    result.initial_search = rec;
    return Status::ok();
  }

  // OnlinePipeline::mergeLatest(): the state changes only once the registration is accepted.
  Result<MergeOutcome> mergeNewest() {
    ProcessedScan& n = *newest;
    ScanOutcome& out = result.scans[n.outcome];
    const std::string where = "scan " + std::to_string(out.scan_index);
    if (out.merged) return Error(where + " is already in the map");
    if (n.labels.empty()) {
      Result<std::vector<PointLabel>> labels = classify(n.scan, n.T_W_B_prior);
      if (!labels) return labels.error().withContext(where + ": ground separation");
      n.labels = std::move(labels).value();
    }
    const auto t0 = Clock::now();
    Result<RegistrationResult> reg = registerScan(n.scan, n.labels, n.T_W_B_prior, where);
    if (!reg) return reg.error();
    MergeOutcome merge{out.scan_index, *reg, secondsSince(t0)};
    // The pipeline's gate: an accepted registration whose covariance exists.
    if (merge.registration.accepted && !stateCovarianceFromRegistration(merge.registration, T_B_L)) {
      merge.registration.accepted = false;
      merge.registration.rejection_reason = "singular information matrix";
    }
    if (!merge.registration.accepted) return merge;

    const Eigen::Isometry3d T_W_B = merge.registration.T_target_source * T_B_L.inverse();
    PointCloud scan_W = transformed(n.scan.cloud_L, T_W_B * T_B_L);
    scan_W.label = n.labels;
    scan_W.line.assign(scan_W.size(), out.scan_index);
    addToMap(scan_W, n.labels);
    if (!out.used) {
      out.num_ground = static_cast<std::size_t>(std::count(n.labels.begin(), n.labels.end(), PointLabel::Ground));
      out.num_non_ground = n.labels.size() - out.num_ground;
      if (n.scan.cloud_L.hasLabel()) out.ground_score = scoreGround(n.labels, n.scan.cloud_L.label);
    }
    out.merged = true;
    out.merged_on_request = true;
    out.registration = merge.registration;
    out.registration_s = merge.registration_s;
    out.T_W_B_prior = n.T_W_B_prior;
    out.T_W_B = T_W_B;
    latest_scan_W = std::move(scan_W);
    if (finished) result.map_W = mapCloud();
    return merge;
  }

  void closeInterval(double t_s) {
    interval.t1_s = t_s;
    interval.ekf_s = interval_ekf_s;
    result.intervals.push_back(interval);
    interval = IntervalOutcome();
    interval.t0_s = t_s;
    interval_ekf_s = 0.0;
  }

  // A scan is processed at the end of its sweep: the robot stands still meanwhile, so the pose is the same, and
  // the EKF has averaged the IMU attitude over the sweep (0.2 deg per sample; the terrain model inherits the
  // scan pose's tilt, and on gentle terrain a 0.1 deg tilt is worth decimetres of position).
  Status processScansUpTo(double t_s) {
    while (!scans_waiting.empty() && scanEnd(scans_waiting.front().record) <= t_s + 1e-9) {
      PendingScan pending = std::move(scans_waiting.front());
      scans_waiting.pop_front();
      const bool had_scan = any_scan_used;
      const double end_s = scanEnd(pending.record);
      TILAM_RETURN_IF_ERROR(processScan(pending));
      if (result.scans.back().used) {
        if (had_scan) closeInterval(end_s);
        interval.terrain_scan_index = uses_terrain ? result.scans.back().scan_index : -1;
      }
    }
    return Status::ok();
  }

  void record(double t_s) {
    result.trajectory.push_back({t_s, ekf->pose()});
    result.position_sigma_m.push_back(std::sqrt(ekf->covariance().topLeftCorner<3, 3>().trace()));
    result.position_covariance_xy_m2.push_back(ekf->covariance().topLeftCorner<2, 2>());
    if (settings.smooth) {
      tick.t_s = t_s;
      tick.filtered = ekf->state();
      tick.filtered_covariance = ekf->covariance();
      filter_steps.push_back(tick);
    }
  }

  // Settles the prediction of this tick for the smoother.
  void notePrediction() {
    if (!settings.smooth) return;
    tick.jacobian = ekf->lastJacobian();
    tick.predicted = ekf->state();
    tick.predicted_covariance = ekf->covariance();
  }

  // The smoothed trajectory replaces the filter's, which is kept beside it.
  void smooth() {
    if (!settings.smooth || filter_steps.empty()) return;
    const std::vector<SmoothedStep> smoothed = smoothFixedInterval(filter_steps);
    result.filter_trajectory = result.trajectory;
    result.filter_position_sigma_m = result.position_sigma_m;
    result.filter_position_covariance_xy_m2 = result.position_covariance_xy_m2;
    for (std::size_t k = 0; k < smoothed.size() && k < result.trajectory.size(); ++k) {
      result.trajectory[k].T_W_B = poseFromState(smoothed[k].state.head<6>());
      result.position_sigma_m[k] = std::sqrt(smoothed[k].covariance.topLeftCorner<3, 3>().trace());
      result.position_covariance_xy_m2[k] = smoothed[k].covariance.topLeftCorner<2, 2>();
    }
    filter_steps.clear();
    filter_steps.shrink_to_fit();
  }

  // The initial state: the origin of W, the IMU's first attitude, plus the injected error.
  void start(const ImuSample& first) {
    Vector6d s0;
    s0 << settings.initial_position_error_m, first.attitude.yaw_rad, first.attitude.pitch_rad, first.attitude.roll_rad;
    Matrix6d P0 = Matrix6d::Zero();
    for (int i = 0; i < 3; ++i) {
      const double sigma = std::max(settings.initial_position_sigma_m, std::abs(settings.initial_position_error_m[i]));
      P0(i, i) = sigma * sigma;
    }
    for (int i = 3; i < 6; ++i) P0(i, i) = settings.initial_attitude_sigma_rad * settings.initial_attitude_sigma_rad;
    ekf.emplace(s0, P0, settings.ekf);
    initial_xy_covariance = P0.topLeftCorner<2, 2>();
    notePrediction();
    interval.t0_s = first.t_s;
  }

  Status step(const ImuSample& sample) {
    if (!ekf) {
      start(sample);
      TILAM_RETURN_IF_ERROR(processScansUpTo(sample.t_s));
      record(sample.t_s);
      last_imu = sample;
      return Status::ok();
    }
    const double t_prev = last_imu->t_s;
    const double dt = sample.t_s - t_prev;
    const auto t0 = Clock::now();
    // Eq. 10 with the mean speed over the interval and the IMU's mean body rate over it.
    const double v = 0.5 * (speed.at(t_prev) + speed.at(sample.t_s));
    ekf->predict(v, sample.rate_B_rad_s, dt);
    notePrediction();
    distance_since_scan_m += std::abs(v) * dt;
    ekf->updateAttitude(sample.attitude);
    if (uses_terrain && terrain) {
      switch (ekf->updateTerrain(*terrain)) {
        case TerrainUpdateOutcome::Applied:
          ++interval.terrain_applied;
          break;
        case TerrainUpdateOutcome::Gated:
          ++interval.terrain_gated;
          break;
        case TerrainUpdateOutcome::NotCovered:
          ++interval.terrain_not_covered;
          break;
        case TerrainUpdateOutcome::NotDue:
          break;
      }
    }
    if (search_window) {
      advanceSearchWindow(v, sample.rate_B_rad_s, dt, sample.attitude);
      if (search_window->travel_m >= settings.init_search.window_m) TILAM_RETURN_IF_ERROR(runInitialSearch(sample.t_s));
    }
    ++interval.steps;
    interval_ekf_s += secondsSince(t0);
    last_imu = sample;
    TILAM_RETURN_IF_ERROR(processScansUpTo(sample.t_s));
    record(sample.t_s);
    return Status::ok();
  }

  // Processes the IMU samples the odometry covers (all of them once finished).
  Status drainImu() {
    while (!imu_waiting.empty() && (finished || (!speed.empty() && speed.lastTime() >= imu_waiting.front().t_s))) {
      const ImuSample sample = imu_waiting.front();
      imu_waiting.pop_front();
      TILAM_RETURN_IF_ERROR(step(sample));
    }
    return Status::ok();
  }

  // Runs `work`; its first error sticks (the state is then half-updated, so no input is taken after it).
  template <class Work>
  Status guarded(Work&& work) {
    if (failed) return *failed;
    if (finished) return Error("the pipeline has finished; it takes no more input");
    Status s = work();
    if (!s) failed = s.error();
    return s;
  }
};

Result<OnlinePipeline> OnlinePipeline::create(const SessionManifest& manifest, const PipelineSettings& settings_in) {
  PipelineSettings settings = settings_in;
  if (settings.ekf_noise_from_session) {
    // Noise-free sensors (a simulation with noise_scale 0) still need positive sigmas for the filter.
    constexpr double kSmallestSigma = 1e-6;
    settings.ekf.attitude_noise_rad = std::max(manifest.imu.attitude_noise_rad, kSmallestSigma);
    settings.ekf.rate_noise_rad_s = manifest.imu.rate_noise_rad_s;
    settings.ekf.rate_bias_rad_s = std::max(manifest.imu.rate_bias_rad_s, kSmallestSigma);
    settings.ekf.speed_noise_m_s = manifest.odometry.speed_noise_m_s;
    settings.ekf.slip_fraction = manifest.odometry.slip_fraction;
  }
  if (Status s = settings.validate(); !s) return s.error().withContext("pipeline settings");
  return OnlinePipeline(std::make_unique<Impl>(manifest, settings));
}

OnlinePipeline::OnlinePipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
OnlinePipeline::OnlinePipeline(OnlinePipeline&&) noexcept = default;
OnlinePipeline& OnlinePipeline::operator=(OnlinePipeline&&) noexcept = default;
OnlinePipeline::~OnlinePipeline() = default;

Status OnlinePipeline::addOdometry(const OdometrySample& sample) {
  Impl& m = *impl_;
  return m.guarded([&]() -> Status {
    if (!std::isfinite(sample.t_s) || !std::isfinite(sample.speed_m_s))
      return Error("odometry: a sample at t = " + std::to_string(sample.t_s) + " s is not finite");
    if (!m.speed.empty() && !(sample.t_s > m.speed.lastTime()))
      return Error("odometry: the sample at t = " + std::to_string(sample.t_s) + " s is not later than the one before");
    m.speed.push_back(sample);
    return m.drainImu();
  });
}

Status OnlinePipeline::addImu(const ImuSample& sample) {
  Impl& m = *impl_;
  return m.guarded([&]() -> Status {
    const bool finite = std::isfinite(sample.t_s) && sample.rate_B_rad_s.allFinite() &&
                        std::isfinite(sample.attitude.yaw_rad) && std::isfinite(sample.attitude.pitch_rad) &&
                        std::isfinite(sample.attitude.roll_rad);
    if (!finite) return Error("imu: the sample at t = " + std::to_string(sample.t_s) + " s is not finite");
    const double previous = !m.imu_waiting.empty() ? m.imu_waiting.back().t_s
                            : m.last_imu           ? m.last_imu->t_s
                                                   : -std::numeric_limits<double>::infinity();
    if (!(sample.t_s > previous))
      return Error("imu: the sample at t = " + std::to_string(sample.t_s) + " s is not later than the one before");
    m.imu_waiting.push_back(sample);
    return m.drainImu();
  });
}

Status OnlinePipeline::addScan(const ScanRecord& record, Scan scan) {
  Impl& m = *impl_;
  return m.guarded([&]() -> Status {
    const std::string where = "scan " + std::to_string(record.index);
    if (!std::isfinite(record.t_s) || !(record.duration_s >= 0.0))
      return Error(where + ": its time or sweep duration is not valid");
    if (record.t_s < m.last_scan_t_s) return Error(where + ": it starts before the scan fed before it");
    m.last_scan_t_s = record.t_s;
    m.scans_waiting.push_back({record, std::move(scan), m.scan_requested});
    m.scan_requested = false;
    // A scan that ends before the newest processed IMU sample waits for the next one, as in a recorded run.
    return Status::ok();
  });
}

Status OnlinePipeline::finish() {
  Impl& m = *impl_;
  if (m.finished) return m.failed ? Status(*m.failed) : Status::ok();
  if (m.failed) return *m.failed;
  m.finished = true;
  if (Status s = m.drainImu(); !s) {
    m.failed = s.error();
    return s;
  }
  // Scans after the last IMU sample cannot be localized; they are listed as unused.
  for (const Impl::PendingScan& pending : m.scans_waiting) {
    ScanOutcome out;
    out.scan_index = pending.record.index;
    out.t_s = pending.record.t_s;
    out.num_points = pending.scan.cloud_L.size();
    m.result.scans.push_back(std::move(out));
  }
  m.scans_waiting.clear();
  // A search whose window the run did not fill searches with what it has.
  if (m.search_window) {
    if (Status s = m.runInitialSearch(m.last_imu->t_s); !s) {
      m.failed = s.error();
      return s;
    }
  }
  if (m.last_imu) m.closeInterval(m.last_imu->t_s);
  m.smooth();
  m.result.map_W = m.mapCloud();
  return Status::ok();
}

void OnlinePipeline::requestScan() { impl_->scan_requested = true; }
bool OnlinePipeline::scanRequested() const { return impl_->scan_requested; }

Result<MergeOutcome> OnlinePipeline::mergeLatest() {
  Impl& m = *impl_;
  if (m.failed) return Error("the pipeline stopped after an error: " + m.failed->message());
  if (!m.newest) return Error("no scan has been processed yet");
  return m.mergeNewest();
}

const PipelineResult& OnlinePipeline::result() const { return impl_->result; }

PointCloud OnlinePipeline::map() const { return impl_->mapCloud(); }

std::size_t OnlinePipeline::mapSize() const { return impl_->map_ground.size() + impl_->map_non_ground.size(); }

const PointCloud& OnlinePipeline::latestScan() const { return impl_->latest_scan_W; }
bool OnlinePipeline::started() const { return impl_->ekf.has_value(); }
double OnlinePipeline::time_s() const { return impl_->last_imu ? impl_->last_imu->t_s : 0.0; }
std::size_t OnlinePipeline::pendingScans() const { return impl_->scans_waiting.size(); }

Result<PipelineResult> runPipeline(const Session& session, const PipelineSettings& settings,
                                   const ProgressCallback& progress) {
  const auto run_start = Clock::now();
  Result<OnlinePipeline> created = OnlinePipeline::create(session.manifest, settings);
  if (!created) return created.error();
  if (session.imu.size() < 2) return Error("the session has no IMU log (needs at least 2 samples)");
  if (session.odometry.empty()) return Error("the session has no odometry log");
  if (session.scans.empty()) return Error("the session has no scans");
  if (session.scans.size() != session.manifest.scans.size())
    return Error("the session's scans and its manifest disagree");
  OnlinePipeline& pipeline = *created;

  for (const OdometrySample& sample : session.odometry) {
    if (Status s = pipeline.addOdometry(sample); !s) return s.error().withContext("odom.csv");
  }
  // Scans in time order.
  std::vector<std::size_t> scan_order(session.scans.size());
  for (std::size_t i = 0; i < scan_order.size(); ++i) scan_order[i] = i;
  std::stable_sort(scan_order.begin(), scan_order.end(), [&](std::size_t a, std::size_t b) {
    return session.manifest.scans[a].t_s < session.manifest.scans[b].t_s;
  });
  for (std::size_t index : scan_order)
    TILAM_RETURN_IF_ERROR(pipeline.addScan(session.manifest.scans[index], session.scans[index]));

  const double end_s = std::max(session.imu.back().t_s, 1e-9);
  double next_report_s = session.imu.front().t_s + 1.0;
  std::size_t scans_reported = 0;
  for (std::size_t k = 0; k < session.imu.size(); ++k) {
    const ImuSample& sample = session.imu[k];
    if (k > 0 && !(sample.t_s > session.imu[k - 1].t_s))
      return Error("imu.csv: sample " + std::to_string(k) + " is not later than the one before");
    TILAM_RETURN_IF_ERROR(pipeline.addImu(sample));
    const std::vector<ScanOutcome>& scans = pipeline.result().scans;
    for (; scans_reported < scans.size(); ++scans_reported) {
      const std::string name = "scan " + std::to_string(scans[scans_reported].scan_index);
      if (!reportProgress(progress, sample.t_s / end_s, name)) return Error("processing cancelled at " + name);
    }
    if (k > 0 && sample.t_s >= next_report_s) {
      next_report_s += 1.0;
      if (!reportProgress(progress, sample.t_s / end_s, "localization"))
        return Error("processing cancelled at t = " + std::to_string(sample.t_s) + " s");
    }
  }
  TILAM_RETURN_IF_ERROR(pipeline.finish());
  PipelineResult result = pipeline.result();
  result.total_s = secondsSince(run_start);
  return result;
}

}  // namespace tilam

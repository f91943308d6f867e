#pragma once
// The localization and mapping pipeline (docs/method.md §Pipeline): TILAM and its two baselines over one session.
//
//   tilam     the paper's method. The EKF (localization/ekf.h) runs at the IMU rate on encoder speed and IMU
//             rates, with the IMU attitude and -- between two scans -- the terrain constraint of the model
//             fitted to the ground points of the last scan. The robot scans about every tilam_spacing_m;
//             at each scan after the first, ICP aligns the non-ground points to the map from the EKF pose,
//             an accepted merge corrects the EKF with the registration's covariance, the scan joins the map
//             and its ground points give the next terrain model.
//   icp-slam  the paper's baseline (§4.1, after Nüchter et al.): the same EKF without the terrain constraint
//             (dead reckoning on encoders and IMU), a scan about every icp_slam_spacing_m, ICP at each.
//   odometry  dead reckoning alone: no ICP; every scan is put into the map at its dead-reckoned pose.
//
// Which scans a method uses: the first, then each scan whose encoder distance since the last used scan is at
// least (1 - scan_spacing_tolerance) times the method's spacing. A session recorded for the baseline (a stop
// every 3 m) therefore serves both: TILAM uses every other stop. Scans a method does not use are left out of
// its map and its run, as if the robot had not stopped there.
//
// The same registration engine and settings serve every method. World frame: the base pose at the start of
// the session is the origin with the IMU's first attitude (docs/method.md §Conventions; the simulator's ground truth
// uses the same frame). The first scan is placed there and defines the map; an injected initial error
// (initial_position_error_m, Table 3) is an error of the EKF's state against that map. Scans are processed at the
// end of their sweep, during which the robot stands still and the EKF averages the IMU attitude.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/localization/ekf.h"
#include "tilam/core/localization/initial_search.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/progress.h"
#include "tilam/core/registration/registration.h"
#include "tilam/core/result.h"
#include "tilam/core/session.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/core/terrain/terrain_model.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// The localization methods of `tilam process --method`.
enum class LocalizationMethod { Tilam, IcpSlam, Odometry };
/// The robot-terrain inclination models of `--terrain`.
enum class TerrainModelKind { Surface, Paper };

const char* toString(LocalizationMethod method);  ///< "tilam", "icp-slam", "odometry"
const char* toString(TerrainModelKind kind);      ///< "surface", "paper"
/// Parses the names above; the error lists the accepted names.
[[nodiscard]] Status fromString(std::string_view text, LocalizationMethod& out);
[[nodiscard]] Status fromString(std::string_view text, TerrainModelKind& out);

/// Every knob of runPipeline.
struct PipelineSettings {
  LocalizationMethod method = LocalizationMethod::Tilam;
  TerrainModelKind terrain = TerrainModelKind::Surface;
  /// false: TILAM without the terrain constraint (ablation, `--no-terrain-update`).
  bool terrain_update = true;
  /// Smooth the run offline (`--smooth`, localization/smoother.h): the trajectory then uses every measurement of
  /// the run; the filter's own is kept (PipelineResult::filter_trajectory). The map and the scans' poses stay
  /// the filter's: they were made online.
  bool smooth = false;
  double tilam_spacing_m = 6.0;         ///< paper §4.1: a TILAM scan about every six metres
  double icp_slam_spacing_m = 3.0;      ///< paper §4.1: the baseline scans every three metres
  double scan_spacing_tolerance = 0.1;  ///< fraction of the spacing the encoder distance may fall short
  /// Error added to the EKF's initial position (`--init-error`, Table 3); the filter is told about it: its
  /// initial sigma per axis is max(initial_position_sigma_m, |error|).
  Eigen::Vector3d initial_position_error_m = Eigen::Vector3d::Zero();
  double initial_position_sigma_m = 0.005;  ///< the start defines W: known to the laser's precision
  /// The initial-position search (`--init-search R`, localization/initial_search.h; off by default): over the
  /// first init_search.window_m of the first interval, the dead-reckoned path is matched against the first scan's
  /// terrain model within init_search.radius_m, and an accepted match resets the EKF's position unless the EKF
  /// already agrees with it and is as certain (TILAM with the terrain constraint only; docs/method.md
  /// §Initial-position search).
  InitialSearchSettings init_search;
  double initial_attitude_sigma_rad = 0.01;
  /// Edge of the voxels that deduplicate the global map (each class separately, so labels survive).
  double map_voxel_m = 0.05;
  /// The terrain model is fitted to the ground points within this horizontal distance of the scan: the robot
  /// drives about tilam_spacing_m before the next scan, plus the model's 2 m fits and a margin.
  double terrain_radius_m = 10.0;
  /// ... reduced to voxel centroids of this edge first. The turntable scan is very dense next to the robot;
  /// against 2 m fits on 0.5 m cells, 0.2 m centroids cost no accuracy and most of the fit's time
  /// (docs/method.md §Deviations).
  double terrain_voxel_m = 0.2;
  /// Copy the sensor sigmas of the session's manifest into the EKF settings (the recorded sensor models).
  bool ekf_noise_from_session = true;
  /// The ICP target is the non-ground map within laser.range_max_m plus this margin (horizontally) of the scan's
  /// EKF position: every point a correspondence or a target normal can use, and a per-scan cost that stays flat
  /// as the map grows (docs/method.md §ICP mapping).
  double registration_target_margin_m = 5.0;

  GroundFilterSettings ground;
  SurfaceTerrainSettings surface;
  PaperTerrainSettings paper;
  EkfSettings ekf;
  RegistrationSettings registration;

  /// Ok, or an Error naming the first bad field (sub-structs prefixed by their name).
  [[nodiscard]] Status validate() const;
};

/// The terrain model built from one scan.
struct TerrainSnapshot {
  int scan_index = 0;
  std::shared_ptr<const SurfaceTerrainModel> surface;  ///< set for TerrainModelKind::Surface
  std::shared_ptr<const PaperTerrainModel> paper;      ///< set for TerrainModelKind::Paper
  double build_s = 0.0;
  const TerrainModel& model() const;
};

/// What happened to one scan of the session.
struct ScanOutcome {
  int scan_index = 0;
  double t_s = 0.0;
  bool used = false;                 ///< the method used this scan
  bool requested = false;            ///< OnlinePipeline::requestScan() asked for it: used whatever the spacing
  double odometry_distance_m = 0.0;  ///< encoder distance since the last used scan, when it was considered
  std::size_t num_points = 0;
  std::size_t num_ground = 0;
  std::size_t num_non_ground = 0;
  /// Against the scan's true labels (simulator), when it has them.
  std::optional<GroundScore> ground_score;
  /// The ICP run (every used scan but the first, for tilam and icp-slam); accepted or not.
  std::optional<RegistrationResult> registration;
  bool merged = false;  ///< the scan joined the map (first scan, accepted ICP, or any scan for odometry)
  /// It joined the map by OnlinePipeline::mergeLatest() (registration and T_W_B are then that merge's).
  bool merged_on_request = false;
  Eigen::Isometry3d T_W_B_prior = Eigen::Isometry3d::Identity();  ///< the EKF pose when the scan was taken
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();        ///< after the ICP correction
  double ground_s = 0.0;                                          ///< ground separation (wall clock)
  double registration_s = 0.0;                                    ///< map preparation and ICP
  double map_s = 0.0;                                             ///< adding the scan to the map
};

/// The EKF work between two used scans (and after the last one).
struct IntervalOutcome {
  double t0_s = 0.0;
  double t1_s = 0.0;
  int terrain_scan_index = -1;  ///< the scan whose terrain model served, -1 for none
  std::size_t steps = 0;        ///< IMU ticks
  std::size_t terrain_applied = 0;
  std::size_t terrain_gated = 0;
  std::size_t terrain_not_covered = 0;
  double ekf_s = 0.0;  ///< prediction and updates (wall clock)
};

/// What the initial-position search did in a run (PipelineSettings::init_search enabled).
struct InitialSearchRecord {
  InitialSearchResult search;
  double t_s = 0.0;       ///< the end of its window: the EKF was reset at this tick when accepted
  double window_m = 0.0;  ///< dead-reckoned travel the window spanned
  /// Where the search put the robot at that tick (the dead-reckoned end of the window plus the offset), and that
  /// position's covariance (the offset's posterior plus the window's dead-reckoning drift); set when a peak
  /// passed the tests (accepted or confirmed).
  Eigen::Vector2d searched_position_W = Eigen::Vector2d::Zero();
  Eigen::Matrix2d searched_covariance_m2 = Eigen::Matrix2d::Zero();
  /// The EKF's position just before and after the search (equal unless it was accepted).
  Eigen::Vector3d position_before_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_after_W = Eigen::Vector3d::Zero();
};

/// The output of one run.
struct PipelineResult {
  PipelineSettings settings;             ///< as run (with the session's sensor sigmas when copied)
  Trajectory trajectory;                 ///< EKF pose at every IMU tick, on the session clock
  std::vector<double> position_sigma_m;  ///< sqrt(trace of the position covariance) at each pose
  /// The x-y block of the position covariance at each pose (m^2): the along-track sigma at a pose is
  /// sqrt(h^T C h) with h its heading (pipeline/run_observability.h).
  std::vector<Eigen::Matrix2d> position_covariance_xy_m2;
  /// With settings.smooth: the trajectory and sigmas above are the smoothed ones, these the filter's.
  Trajectory filter_trajectory;
  std::vector<double> filter_position_sigma_m;
  std::vector<Eigen::Matrix2d> filter_position_covariance_xy_m2;
  PointCloud map_W;  ///< merged scans, deduplicated; label = ground split, line = scan index
  std::vector<ScanOutcome> scans;
  std::vector<IntervalOutcome> intervals;
  std::vector<TerrainSnapshot> terrain_models;
  /// Set when settings.init_search is enabled and the run reached its first scan.
  std::optional<InitialSearchRecord> initial_search;
  double total_s = 0.0;  ///< wall clock of the whole run (everything above)
};

/// What OnlinePipeline::mergeLatest() did.
struct MergeOutcome {
  int scan_index = 0;
  RegistrationResult registration;  ///< accepted: the scan joined the map at registration.T_target_source
  double registration_s = 0.0;      ///< map preparation and ICP (wall clock)
};

/// The pipeline fed one measurement at a time, as a robot produces them (tilam-robot); runPipeline feeds a
/// recorded session through it, so the two give the same result.
///
/// Feed each stream in time order; the streams may interleave in any way. An IMU sample is processed once the
/// odometry reaches its time (the encoder speed is interpolated between samples) or at finish(); a scan is
/// processed at the first IMU sample at or after the end of its sweep. The state only grows by what is fed:
/// the per-scan cost does not grow with the map (the ICP target is the map near the scan, kept in a voxel map
/// updated at each merge). Not thread-safe: one thread feeds and reads it.
class OnlinePipeline {
 public:
  /// `manifest` describes the robot and its sensors (its scan list is not used). Errors: invalid settings.
  static Result<OnlinePipeline> create(const SessionManifest& manifest, const PipelineSettings& settings);
  OnlinePipeline(OnlinePipeline&&) noexcept;
  OnlinePipeline& operator=(OnlinePipeline&&) noexcept;
  ~OnlinePipeline();

  /// Errors (the pipeline then refuses further input): a sample earlier than the one before, a non-finite value,
  /// input after finish(), the errors of processing a scan (its index named).
  [[nodiscard]] Status addOdometry(const OdometrySample& sample);
  [[nodiscard]] Status addImu(const ImuSample& sample);
  /// `record` gives the scan's index, start time and sweep duration; scan.cloud_L its points.
  [[nodiscard]] Status addScan(const ScanRecord& record, Scan scan);
  /// End of input: processes what waits for odometry, lists scans after the last IMU sample as unused, closes the
  /// last interval. Idempotent.
  [[nodiscard]] Status finish();

  /// Everything so far; map_W is filled by finish() (map() has it meanwhile). The trajectory has one pose per
  /// processed IMU sample; scans lists the processed scans in time order.
  const PipelineResult& result() const;
  /// The merged scans, deduplicated (as PipelineResult::map_W). O(map size).
  PointCloud map() const;
  std::size_t mapSize() const;  ///< map().size(), without building the map
  /// The newest used scan in W at its corrected pose, label = its ground split, line = its index; empty before.
  const PointCloud& latestScan() const;
  /// The next scan added (addScan after this call) is used whatever the spacing rule says (ScanOutcome::requested);
  /// the spacing then counts from it as from any used scan. Several requests before that scan are one.
  void requestScan();
  bool scanRequested() const;  ///< a request waits for the next addScan

  /// Registers the newest processed scan against the map now, if it is not in it (skipped by the spacing rule,
  /// rejected by the ICP gate): from its prior pose (ScanOutcome::T_W_B_prior, the EKF pose when it was taken),
  /// with the pipeline's registration settings, gate and local target. Accepted: the scan joins the map and
  /// becomes latestScan(); its outcome gets merged, merged_on_request, registration and T_W_B. Rejected: nothing
  /// changes. The EKF is not corrected (the
  /// measurement lies in the past of the filter's state), the terrain model and the spacing rule are unchanged.
  /// Errors: no scan processed yet, the newest scan already in the map ("scan k is already in the map"), a
  /// pipeline that failed, the registration's errors; the state is then unchanged. Also after finish()
  /// (result().map_W follows).
  Result<MergeOutcome> mergeLatest();

  bool started() const;              ///< an IMU sample has been processed (the EKF runs)
  double time_s() const;             ///< time of the newest processed IMU sample (0 before)
  std::size_t pendingScans() const;  ///< scans fed but not processed yet

 private:
  struct Impl;
  explicit OnlinePipeline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Runs `settings.method` over `session`. Needs the IMU and odometry logs and at least one scan. Errors:
/// invalid settings, missing logs, a scan that cannot be processed (its index named), cancellation.
/// `progress` is called per IMU second and per scan.
Result<PipelineResult> runPipeline(const Session& session, const PipelineSettings& settings,
                                   const ProgressCallback& progress = {});

/// The covariance, in EKF state coordinates of T_W_B (x y z yaw pitch roll), of a registration of a scan in the
/// laser frame L against a map in W: the registration's covariance (final_cost / (num_inliers - 6)) *
/// information^-1 in its right-perturbation tangent, mapped through T_W_B = T_W_L T_B_L^-1. Empty when the
/// information is singular or there are fewer than kMinRegistrationInliers inliers.
std::optional<Matrix6d> stateCovarianceFromRegistration(const RegistrationResult& registration,
                                                        const Eigen::Isometry3d& T_B_L);

}  // namespace tilam

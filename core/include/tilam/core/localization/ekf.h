#pragma once
// The pose EKF of TILAM (docs/method.md §EKF, the paper's eq. 10-11 with its errata).
//
// State s = [x y z yaw pitch roll bx by bz q tx ty]: the paper's six -- the base origin in W (metres) and the
// attitude of B in W in the one convention of rotation.h (ZYX, positive pitch = nose down; the paper's
// alpha = -pitch) -- plus the three gyro biases (rad/s). The biases are ours (docs/method.md §Deviations): an
// unmodelled gyro bias makes the integrated attitude lag the IMU's while the filter is confident of it, and on
// gentle terrain the terrain constraint turns that lag into position error. With the biases estimated
// (observable at once while the robot stands for a scan) the attitude states are unbiased.
//
// The odometry-scale state q (ours, switchable: EkfSettings::estimate_odometry_scale) is the ground speed over
// the encoder speed, 1 / (1 + slip): a first-order Gauss-Markov process about 1 with the slip's sigma and
// correlation time. Every position measurement (ICP, and for TILAM the terrain) then also measures the recent
// slip through the covariance, and the filter carries it forward instead of treating slip as white. Switched off,
// q stays exactly 1 with zero variance (the slip is then a random walk of the position in the process noise, as
// before): an inactive state, never updated.
//
// The model-tilt states (tx, ty) (ours, switchable: EkfSettings::estimate_model_tilt) are the small rotation about
// W's x and y axes, through the scan position, by which the current terrain model is tilted against the true
// terrain: the model is fitted to ground points placed with the scan pose, so it inherits that pose's pitch and
// roll error, and on gentle terrain a 0.1 deg tilt biases every constraint of the interval alike (docs/method.md
// §Estimator upgrades). Each new model restarts them (beginTerrainModel): mean 0, covariance the scan pose's
// pitch and roll covariance turned into W's axes, no correlation with the rest of the state (the IMU re-measures
// the attitude at its rate, so the scan-time attitude error and the present one decorrelate within seconds). The
// restart takes effect at the next predict(), as a transition with zero rows for the tilt and the prior as its
// noise, so the smoother's record stays a Markov chain. Switched off, they stay exactly 0 with zero variance.
//
// Prediction (eq. 10): p += dt * R(yaw, pitch, roll) * (q v, 0, 0) with v the encoder forward speed (no slip
// sideways or up, as the paper assumes), and (yaw, pitch, roll) += dt * E(pitch, roll) * (w - b) with w the
// IMU body rates; b is a slow random walk. E is eulerRatesFromBodyRates: the paper's B with its rows put in
// state order (docs/method.md §Errata); the first column of R is the paper's A times (v, 0, 0), derived from the
// convention rather than copied (A's typos do not touch its first column). The Jacobian F = ds'/ds is
// analytic.
//
// Measurements:
//   * IMU attitude (eq. 11, left side): the NAV440 reports yaw, pitch and roll; h(s) = (yaw, pitch, roll).
//   * Terrain (eq. 11, right side): the terrain model predicts the attitude (and, for the surface model, the
//     base height) of a robot standing at the state's position and heading. The paper compares the IMU
//     angles directly with that prediction. We split it in two equivalent, better-conditioned parts: the IMU
//     measures the attitude states (above), and the terrain adds the constraint
//         0 = (pitch, roll[, yaw]) - model(x, y, z, yaw)   and   0 = z - model_z(x, y, yaw),
//     whose noise is the model's own uncertainty. With the tilt states the model's prediction is first
//     untilted: attitude - G(yaw) (tx, ty) and z - (tx (y - y0) - ty (x - x0)), (x0, y0) the model's anchor, with
//     G(yaw) = [[-sin yaw, cos yaw], [cos yaw, sin yaw]] the pitch and roll of a small W-axis rotation seen at
//     heading yaw (exact at zero pitch and roll; 1.5 % off at 10 deg, on a 0.1 deg tilt). Together they carry the
//     paper's information (IMU attitude against the model at the state), keep the IMU noise and the model error apart
//     (they are independent), and keep the attitude states observed, which the prediction needs. A terrain constraint
//     is applied at most once per terrain_update_spacing_m of travel: the model error is a function of position, so
//     repeating it at the same place (standing) would count the same error many times.
//   * Pose (ICP): an accepted merge measures the whole pose with the covariance of the registration.
//
// Updates use the Joseph form and re-symmetrise, so P stays symmetric positive definite; angle residuals and
// angle states are wrapped to (-pi, pi]. Not thread-safe (one filter per thread); cheap to copy.

#include <optional>

#include <Eigen/Geometry>

#include "tilam/core/result.h"
#include "tilam/core/rotation.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {

/// A pose as [x y z yaw pitch roll], and its covariance.
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
/// The EKF state [x y z yaw pitch roll bx by bz q tx ty], and its covariance.
inline constexpr int kEkfStateSize = 12;
using EkfState = Eigen::Matrix<double, kEkfStateSize, 1>;
using EkfCovariance = Eigen::Matrix<double, kEkfStateSize, kEkfStateSize>;

/// Indices into the EKF state.
enum EkfIndex : int {
  kStateX = 0,
  kStateY = 1,
  kStateZ = 2,
  kStateYaw = 3,
  kStatePitch = 4,
  kStateRoll = 5,
  kStateBiasX = 6,   ///< gyro bias about x_B, rad/s (then y_B, z_B)
  kStateScale = 9,   ///< odometry scale q: ground speed / encoder speed (1 when not estimated)
  kStateTiltX = 10,  ///< the terrain model's tilt about x_W, rad (0 when not estimated); then about y_W
  kStateTiltY = 11,
};

/// The pose of a pose vector (the first six entries of a state), and back.
Eigen::Isometry3d poseFromState(const Vector6d& s);
Vector6d stateFromPose(const Eigen::Isometry3d& T_W_B);

/// The noise models of the filter. Sensor sigmas default to the session's sensor structs (session.h); the
/// pipeline copies them from the manifest.
struct EkfSettings {
  // Process noise.
  double speed_noise_m_s = 0.002;         ///< white noise of one encoder speed sample (1 sigma)
  double slip_fraction = 0.03;            ///< slowly varying wheel slip, 1 sigma, fraction of the speed
  double slip_correlation_time_s = 20.0;  ///< its correlation time: the slip acts as a random walk of the
                                          ///< position with spectral density 2 slip^2 tau v^2 (m^2/s),
                                          ///< or is the odometry-scale state's Gauss-Markov process
  /// Estimate the odometry scale q (`--estimate-scale`): the slip becomes a state, learned from every position
  /// measurement, instead of process noise.
  bool estimate_odometry_scale = false;
  /// Estimate each terrain model's tilt (tx, ty) (`--estimate-tilt`): the scan pose's pitch and roll error that
  /// the model inherits, learned from the interval's constraints instead of biasing them all.
  bool estimate_model_tilt = false;
  double lateral_speed_fraction = 0.01;       ///< sideways and vertical slip, 1 sigma, fraction of the speed
  double rate_noise_rad_s = 0.002;            ///< white noise of the IMU body rates
  double rate_bias_rad_s = 0.001;             ///< 1 sigma of the gyro bias at the start (the bias states' prior)
  double rate_bias_walk_rad_s_sqrt_s = 1e-5;  ///< random walk of the gyro bias (rad/s per sqrt(s))
  // Measurement noise.
  double attitude_noise_rad = 0.0035;  ///< IMU yaw/pitch/roll, 1 sigma
  /// Lower bounds of the terrain model's sigmas: the robot is not a rigid plate on a fitted surface (tyres,
  /// grass, the model's smoothing), whatever the fit residuals say.
  double terrain_min_angle_sigma_rad = 0.004;
  double terrain_min_height_sigma_m = 0.01;
  /// Horizontal travel between two terrain constraints. The model's error is a smooth function of position
  /// (its fits span metres), so constraints close together repeat the same error; 0.5 to 1 m keeps the
  /// constraints about independent (docs/method.md §Deviations).
  double terrain_update_spacing_m = 0.5;
  /// Mahalanobis gate of a terrain constraint (chi-square, 3 degrees of freedom, 99.9 %): a prediction this
  /// far from the state (edge of the model, a misfit) is skipped, not applied.
  double terrain_gate_chi2 = 16.27;
  /// Lower bounds of the ICP pose covariance: the registration's Hessian is overconfident (correlated
  /// neighbours, sampling), and a scan is only as good as the laser's centimetre noise.
  double icp_min_translation_sigma_m = 0.005;
  double icp_min_rotation_sigma_rad = 0.001;

  /// Ok, or an Error naming the first non-finite or out-of-range field.
  [[nodiscard]] Status validate() const;
};

/// What a terrain update did.
enum class TerrainUpdateOutcome {
  Applied,     ///< the constraint was applied
  NotDue,      ///< less than terrain_update_spacing_m since the last one
  NotCovered,  ///< the model does not cover the state's position
  Gated,       ///< rejected by the Mahalanobis gate
};

/// The filter.
class PoseEkf {
 public:
  /// Starts at pose s0 with covariance P0 (symmetric positive definite; else std::invalid_argument), zero gyro
  /// biases with sigma settings.rate_bias_rad_s; settings validated (std::invalid_argument on failure: a
  /// broken precondition of the caller).
  PoseEkf(const Vector6d& s0, const Matrix6d& P0, const EkfSettings& settings);

  const EkfState& state() const noexcept { return s_; }
  const EkfCovariance& covariance() const noexcept { return P_; }
  Vector6d poseState() const { return s_.head<6>(); }
  Eigen::Isometry3d pose() const { return poseFromState(s_.head<6>()); }
  const EkfSettings& settings() const noexcept { return settings_; }

  /// Eq. 10 over dt_s >= 0 with forward speed v (m/s) and body rates w (rad/s).
  void predict(double speed_m_s, const Eigen::Vector3d& rate_B_rad_s, double dt_s);
  /// The Jacobian of the last predict() (with the odometry scale's decay; I before any and for dt = 0): what the
  /// fixed-interval smoother (smoother.h) needs.
  const EkfCovariance& lastJacobian() const noexcept { return last_jacobian_; }

  /// The IMU attitude measurement (eq. 11, left side). Returns the squared Mahalanobis distance of the
  /// innovation.
  double updateAttitude(const EulerZYX& measured);

  /// The terrain constraint of `model` at the current state (see the header comment).
  TerrainUpdateOutcome updateTerrain(const TerrainModel& model);

  /// A pose measurement T_W_B with covariance `covariance` (6x6 in state coordinates: x y z yaw pitch roll).
  /// The settings' ICP floors are added to its diagonal. Returns the squared Mahalanobis distance.
  double updatePose(const Eigen::Isometry3d& T_W_B, const Matrix6d& covariance);

  /// A new terrain model, fitted to a scan taken at the current state (its base position `anchor_W`), serves
  /// from now on: restarts the spacing of terrain constraints and, with estimate_model_tilt, the tilt states
  /// (header comment; in effect from the next predict(), or updateTerrain() if that comes first).
  void beginTerrainModel(const Eigen::Vector3d& anchor_W);
  const Eigen::Vector3d& terrainAnchor() const noexcept { return terrain_anchor_W_; }

  /// Replaces the position states by `position_W` with covariance `covariance` (3 x 3, symmetric positive
  /// definite; else std::invalid_argument) and sets their cross-covariances with the other states to zero: a
  /// position known from outside the filter's model, independent of what the filter knows (the initial-position
  /// search, initial_search.h). Restarts the terrain spacing: the position has jumped.
  void resetPosition(const Eigen::Vector3d& position_W, const Eigen::Matrix3d& covariance);

  // The pieces, exposed for the tests (finite differences, closed-form Kalman filter).
  /// The predicted state (eq. 10).
  static EkfState predictState(const EkfState& s, double speed_m_s, const Eigen::Vector3d& rate_B_rad_s, double dt_s);
  /// d predictState / d s, analytic.
  static EkfCovariance predictJacobian(const EkfState& s, double speed_m_s, const Eigen::Vector3d& rate_B_rad_s,
                                       double dt_s);
  /// The process noise added over one prediction.
  EkfCovariance processNoise(const EkfState& s, double speed_m_s, double dt_s) const;
  /// The odometry scale's Gauss-Markov factor over dt: exp(-dt / slip_correlation_time_s).
  double scaleDecay(double dt_s) const;

  /// The terrain constraint at s: residual r(s) (0 is the measurement), its Jacobian dr/ds and its noise
  /// covariance; rows are the predicted quantities in the order yaw, pitch, roll, z (those the model predicts).
  /// The tilt states of s untilt the model about `anchor_W` (header comment); with zero tilt the anchor does not
  /// matter.
  struct TerrainConstraint {
    Eigen::VectorXd residual;
    Eigen::MatrixXd jacobian;
    Eigen::MatrixXd noise;
    int pitch_row = 0;  ///< the pitch row (1 when the model predicts yaw); roll is the next one

    /// The pitch and roll rows: what the terrain tells of the horizontal position (terrain/observability.h, the
    /// initial-position search).
    Eigen::Vector2d attitudeResidual() const { return residual.segment<2>(pitch_row); }
    /// d(pitch, roll residual) / d(x, y).
    Eigen::Matrix2d attitudeJacobianXy() const { return jacobian.block<2, 2>(pitch_row, kStateX); }
    Eigen::Matrix2d attitudeNoise() const { return noise.block<2, 2>(pitch_row, pitch_row); }
  };
  /// Empty when the model does not cover s.
  std::optional<TerrainConstraint> terrainConstraint(const EkfState& s, const TerrainModel& model) const {
    return terrainConstraint(s, model, settings_, terrain_anchor_W_);
  }
  /// The same under `settings` (its terrain floors), without a filter: what terrain/observability.h uses, so that
  /// its information is that of the constraint the filter applies.
  static std::optional<TerrainConstraint> terrainConstraint(const EkfState& s, const TerrainModel& model,
                                                            const EkfSettings& settings,
                                                            const Eigen::Vector3d& anchor_W = Eigen::Vector3d::Zero());
  /// The small-rotation map G(yaw) of the header comment: (pitch, roll) offsets of a tilt (tx, ty) about W's axes.
  static Eigen::Matrix2d tiltToAttitude(double yaw_rad);

 private:
  // Kalman update with innovation y = z - h(s) (angles already wrapped), H = dh/ds, noise R. Returns y^T S^-1 y.
  double update(const Eigen::VectorXd& innovation, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R);
  double mahalanobis(const Eigen::VectorXd& innovation, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) const;

  EkfState s_;
  EkfCovariance P_;
  EkfSettings settings_;
  std::optional<Eigen::Vector2d> last_terrain_xy_;
  Eigen::Vector3d terrain_anchor_W_ = Eigen::Vector3d::Zero();
  /// The tilt prior of a model begun since the last predict(), which applies it.
  std::optional<Eigen::Matrix2d> pending_tilt_prior_;
  EkfCovariance last_jacobian_ = EkfCovariance::Identity();
};

}  // namespace tilam

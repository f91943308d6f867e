#include "tilam/core/localization/ekf.h"

#include "../settings_check.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace tilam {
namespace {

using core_detail::requireNonNegative;
using core_detail::requirePositive;

template <class State>
EulerZYX eulerOf(const State& s) {
  return {s[kStateYaw], s[kStatePitch], s[kStateRoll]};
}

template <class State>
void wrapAngles(State& s) {
  s[kStateYaw] = wrapAngle(s[kStateYaw]);
  s[kStateRoll] = wrapAngle(s[kStateRoll]);
  // Pitch stays in (-pi/2, pi/2) for a ground robot; wrapping it alone would not be a valid Euler triple.
}

template <class Matrix>
bool isSpd(const Matrix& P) {
  if (!P.allFinite() || !P.isApprox(P.transpose(), 1e-9)) return false;
  return Eigen::LLT<Matrix>(P).info() == Eigen::Success;
}

}  // namespace

Eigen::Isometry3d poseFromState(const Vector6d& s) { return makeTransform(s.head<3>(), eulerOf(s)); }

Vector6d stateFromPose(const Eigen::Isometry3d& T_W_B) {
  const EulerZYX e = eulerFromRotation(T_W_B.linear());
  Vector6d s;
  s << T_W_B.translation(), e.yaw_rad, e.pitch_rad, e.roll_rad;
  return s;
}

Status EkfSettings::validate() const {
  TILAM_RETURN_IF_ERROR(requireNonNegative("speed_noise_m_s", speed_noise_m_s));
  TILAM_RETURN_IF_ERROR(requireNonNegative("slip_fraction", slip_fraction));
  TILAM_RETURN_IF_ERROR(requirePositive("slip_correlation_time_s", slip_correlation_time_s));
  TILAM_RETURN_IF_ERROR(requireNonNegative("lateral_speed_fraction", lateral_speed_fraction));
  TILAM_RETURN_IF_ERROR(requireNonNegative("rate_noise_rad_s", rate_noise_rad_s));
  TILAM_RETURN_IF_ERROR(requirePositive("rate_bias_rad_s", rate_bias_rad_s));
  TILAM_RETURN_IF_ERROR(requireNonNegative("rate_bias_walk_rad_s_sqrt_s", rate_bias_walk_rad_s_sqrt_s));
  TILAM_RETURN_IF_ERROR(requirePositive("attitude_noise_rad", attitude_noise_rad));
  TILAM_RETURN_IF_ERROR(requirePositive("terrain_min_angle_sigma_rad", terrain_min_angle_sigma_rad));
  TILAM_RETURN_IF_ERROR(requirePositive("terrain_min_height_sigma_m", terrain_min_height_sigma_m));
  TILAM_RETURN_IF_ERROR(requireNonNegative("terrain_update_spacing_m", terrain_update_spacing_m));
  TILAM_RETURN_IF_ERROR(requirePositive("terrain_gate_chi2", terrain_gate_chi2));
  TILAM_RETURN_IF_ERROR(requirePositive("icp_min_translation_sigma_m", icp_min_translation_sigma_m));
  TILAM_RETURN_IF_ERROR(requirePositive("icp_min_rotation_sigma_rad", icp_min_rotation_sigma_rad));
  return Status::ok();
}

PoseEkf::PoseEkf(const Vector6d& s0, const Matrix6d& P0, const EkfSettings& settings) : settings_(settings) {
  if (const Status status = settings.validate(); !status) throw std::invalid_argument("PoseEkf: " + status.message());
  if (!s0.allFinite()) throw std::invalid_argument("PoseEkf: non-finite initial state");
  if (!isSpd(P0)) throw std::invalid_argument("PoseEkf: initial covariance is not symmetric positive definite");
  s_.setZero();
  s_.head<6>() = s0;
  s_[kStateScale] = 1.0;
  P_.setZero();
  P_.topLeftCorner<6, 6>() = P0;
  P_.block<3, 3>(kStateBiasX, kStateBiasX) =
      Eigen::Matrix3d::Identity() * settings.rate_bias_rad_s * settings.rate_bias_rad_s;
  if (settings.estimate_odometry_scale) P_(kStateScale, kStateScale) = settings.slip_fraction * settings.slip_fraction;
  wrapAngles(s_);
}

// Eq. 10. Position: the first column of R(yaw, pitch, roll) = (c_yaw c_pitch, s_yaw c_pitch, -s_pitch) times q v
// (lateral and vertical body speeds are zero). Angles: E(pitch, roll) (w - b) (rotation.h). Biases and q: constant
// here (q's mean reversion is predict()'s, it needs the settings).
EkfState PoseEkf::predictState(const EkfState& s, double v, const Eigen::Vector3d& w_measured, double dt) {
  const double cy = std::cos(s[kStateYaw]), sy = std::sin(s[kStateYaw]);
  const double cp = std::cos(s[kStatePitch]), sp = std::sin(s[kStatePitch]);
  const Eigen::Vector3d w = w_measured - s.segment<3>(kStateBiasX);
  EkfState out = s;
  out.head<3>() += dt * s[kStateScale] * v * Eigen::Vector3d(cy * cp, sy * cp, -sp);
  out.segment<3>(kStateYaw) += dt * eulerRatesFromBodyRates(eulerOf(s)) * w;
  wrapAngles(out);
  return out;
}

EkfCovariance PoseEkf::predictJacobian(const EkfState& s, double v, const Eigen::Vector3d& w_measured, double dt) {
  const double cy = std::cos(s[kStateYaw]), sy = std::sin(s[kStateYaw]);
  const double cp = std::cos(s[kStatePitch]), sp = std::sin(s[kStatePitch]);
  const double cr = std::cos(s[kStateRoll]), sr = std::sin(s[kStateRoll]);
  const double tp = sp / cp;
  const Eigen::Vector3d w = w_measured - s.segment<3>(kStateBiasX);
  const double q = s[kStateScale];
  EkfCovariance F = EkfCovariance::Identity();
  F.block<3, 3>(kStateYaw, kStateBiasX) = -dt * eulerRatesFromBodyRates(eulerOf(s));
  // d position / d (yaw, pitch, q); roll does not move the x axis of B.
  F.block<3, 1>(0, kStateYaw) += dt * q * v * Eigen::Vector3d(-sy * cp, cy * cp, 0.0);
  F.block<3, 1>(0, kStatePitch) += dt * q * v * Eigen::Vector3d(-cy * sp, -sy * sp, -cp);
  F.block<3, 1>(0, kStateScale) = dt * v * Eigen::Vector3d(cy * cp, sy * cp, -sp);
  // d (E w) / d (pitch, roll) with yaw_dot = (sr wy + cr wz) / cp, pitch_dot = cr wy - sr wz,
  // roll_dot = wx + (sr wy + cr wz) tp.
  const double a = sr * w.y() + cr * w.z();  // d a / d roll = b
  const double b = cr * w.y() - sr * w.z();
  F(kStateYaw, kStatePitch) += dt * a * sp / (cp * cp);
  F(kStateYaw, kStateRoll) += dt * b / cp;
  F(kStatePitch, kStateRoll) += dt * (-a);
  F(kStateRoll, kStatePitch) += dt * a / (cp * cp);
  F(kStateRoll, kStateRoll) += dt * b * tp;
  return F;
}

EkfCovariance PoseEkf::processNoise(const EkfState& s, double v, double dt) const {
  const EkfSettings& c = settings_;
  const Eigen::Matrix3d R = rotationFromEuler(eulerOf(s));
  // Body-frame position noise over dt: white speed noise, slip as a random walk of the position
  // (variance 2 slip^2 tau v^2 dt), sideways and vertical slip.
  // With the scale estimated the slip is the state's, not the position's noise.
  const double speed = std::abs(v);
  const double slip_walk = c.estimate_odometry_scale ? 0.0
                                                     : 2.0 * c.slip_fraction * c.slip_fraction *
                                                           c.slip_correlation_time_s * speed * speed * dt;
  const double forward = c.speed_noise_m_s * c.speed_noise_m_s * dt * dt * (speed > 0.0 ? 1.0 : 0.0) + slip_walk;
  const double side = std::pow(c.lateral_speed_fraction * speed * dt, 2);
  const Eigen::Matrix3d Q_B = Eigen::Vector3d(forward, side, side).asDiagonal();
  const Eigen::Matrix3d E = eulerRatesFromBodyRates(eulerOf(s));
  const double rate_var = c.rate_noise_rad_s * c.rate_noise_rad_s * dt * dt;
  EkfCovariance Q = EkfCovariance::Zero();
  Q.topLeftCorner<3, 3>() = R * Q_B * R.transpose();
  Q.block<3, 3>(kStateYaw, kStateYaw) = rate_var * E * E.transpose();
  Q.block<3, 3>(kStateBiasX, kStateBiasX) =
      Eigen::Matrix3d::Identity() * c.rate_bias_walk_rad_s_sqrt_s * c.rate_bias_walk_rad_s_sqrt_s * dt;
  if (c.estimate_odometry_scale) {
    const double phi = scaleDecay(dt);
    Q(kStateScale, kStateScale) = c.slip_fraction * c.slip_fraction * (1.0 - phi * phi);
  }
  return Q;
}

double PoseEkf::scaleDecay(double dt_s) const { return std::exp(-dt_s / settings_.slip_correlation_time_s); }

void PoseEkf::predict(double v, const Eigen::Vector3d& w, double dt) {
  if (!(dt >= 0.0) || !std::isfinite(v) || !w.allFinite())
    throw std::invalid_argument("PoseEkf::predict: dt must be >= 0 and the inputs finite");
  last_jacobian_.setIdentity();
  if (dt == 0.0 && !pending_tilt_prior_) return;
  EkfCovariance F = predictJacobian(s_, v, w, dt);
  EkfCovariance Q = processNoise(s_, v, dt);
  s_ = predictState(s_, v, w, dt);
  if (settings_.estimate_odometry_scale) {
    // q's Gauss-Markov mean reversion towards 1 over dt.
    const double phi = scaleDecay(dt);
    s_[kStateScale] = 1.0 + phi * (s_[kStateScale] - 1.0);
    F.row(kStateScale) *= phi;
  }
  if (pending_tilt_prior_) {
    // A new model's tilt: independent of the old one and of the rest of the state, its prior as the noise.
    s_.segment<2>(kStateTiltX).setZero();
    F.middleRows<2>(kStateTiltX).setZero();
    Q.block<2, 2>(kStateTiltX, kStateTiltX) = *pending_tilt_prior_;
    pending_tilt_prior_.reset();
  }
  P_ = F * P_ * F.transpose() + Q;
  last_jacobian_ = F;
  P_ = 0.5 * (P_ + P_.transpose());
}

Eigen::Matrix2d PoseEkf::tiltToAttitude(double yaw) {
  // A rotation w = (tx, ty, 0) about W's axes is R_z(-yaw) w = (c tx + s ty, -s tx + c ty, 0) about the level
  // body axes: roll about x_B, pitch about y_B (rotation.h's convention, positive pitch = nose down).
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix2d G;
  G << -s, c,  // pitch
      c, s;    // roll
  return G;
}

void PoseEkf::beginTerrainModel(const Eigen::Vector3d& anchor_W) {
  last_terrain_xy_.reset();
  terrain_anchor_W_ = anchor_W;
  if (!settings_.estimate_model_tilt) return;
  // The model inherits the scan pose's attitude error e = (pitch, roll) error; as a tilt about W's axes that is
  // G^-1 e = G e (G is its own inverse), so its covariance is G P_e G^T.
  const Eigen::Matrix2d G = tiltToAttitude(s_[kStateYaw]);
  const Eigen::Matrix2d P_e = P_.block<2, 2>(kStatePitch, kStatePitch);
  pending_tilt_prior_ = G * P_e * G.transpose();
}

double PoseEkf::mahalanobis(const Eigen::VectorXd& y, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) const {
  const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
  return y.dot(S.ldlt().solve(y));
}

double PoseEkf::update(const Eigen::VectorXd& y, const Eigen::MatrixXd& H, const Eigen::MatrixXd& R) {
  const Eigen::MatrixXd S = H * P_ * H.transpose() + R;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  const Eigen::MatrixXd K = ldlt.solve(H * P_).transpose();  // P H^T S^-1 (S, P symmetric)
  const double d2 = y.dot(ldlt.solve(y));
  s_ += K * y;
  wrapAngles(s_);
  // Joseph form: (I - K H) P (I - K H)^T + K R K^T stays symmetric positive definite.
  const EkfCovariance I_KH = EkfCovariance::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  return d2;
}

double PoseEkf::updateAttitude(const EulerZYX& m) {
  Eigen::VectorXd y(3);
  y << wrapAngle(m.yaw_rad - s_[kStateYaw]), wrapAngle(m.pitch_rad - s_[kStatePitch]),
      wrapAngle(m.roll_rad - s_[kStateRoll]);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, kEkfStateSize);
  H(0, kStateYaw) = H(1, kStatePitch) = H(2, kStateRoll) = 1.0;
  const Eigen::MatrixXd R =
      Eigen::MatrixXd::Identity(3, 3) * (settings_.attitude_noise_rad * settings_.attitude_noise_rad);
  return update(y, H, R);
}

std::optional<PoseEkf::TerrainConstraint> PoseEkf::terrainConstraint(const EkfState& s, const TerrainModel& model,
                                                                     const EkfSettings& settings,
                                                                     const Eigen::Vector3d& anchor_W) {
  const std::optional<TerrainPrediction> p = model.predict(s.head<3>(), s[kStateYaw]);
  if (!p) return std::nullopt;
  // Rows of the prediction: yaw, pitch, roll, z; columns of its Jacobian: x, y, z, yaw.
  const int state_of_row[4] = {kStateYaw, kStatePitch, kStateRoll, kStateZ};
  const double predicted[4] = {p->attitude.yaw_rad, p->attitude.pitch_rad, p->attitude.roll_rad, p->z_m};
  const bool present[4] = {p->has_yaw, true, true, p->has_height};
  const int state_of_column[4] = {kStateX, kStateY, kStateZ, kStateYaw};
  int rows = 0;
  for (bool b : present) rows += b ? 1 : 0;
  // The model's tilt (tx, ty) about the anchor is taken out of its prediction: the true attitude is the model's
  // minus G(yaw) t, the true height the model's minus tx (y - y0) - ty (x - x0).
  const double tx = s[kStateTiltX], ty = s[kStateTiltY];
  const Eigen::Matrix2d G = tiltToAttitude(s[kStateYaw]);
  const double c_yaw = std::cos(s[kStateYaw]), s_yaw = std::sin(s[kStateYaw]);
  Eigen::Matrix2d dG_dyaw;
  dG_dyaw << -c_yaw, -s_yaw, -s_yaw, c_yaw;
  TerrainConstraint c;
  c.residual = Eigen::VectorXd::Zero(rows);
  c.jacobian = Eigen::MatrixXd::Zero(rows, kEkfStateSize);
  c.noise = Eigen::MatrixXd::Zero(rows, rows);
  c.pitch_row = p->has_yaw ? 1 : 0;
  int row = 0;
  for (int q = 0; q < 4; ++q) {
    if (!present[q]) continue;
    const double value = s[state_of_row[q]] - predicted[q];
    c.residual[row] = q == 3 ? value : wrapAngle(value);
    c.jacobian(row, state_of_row[q]) = 1.0;
    for (int k = 0; k < 4; ++k) c.jacobian(row, state_of_column[k]) -= p->jacobian(q, k);
    const double floor = q == 3 ? settings.terrain_min_height_sigma_m : settings.terrain_min_angle_sigma_rad;
    c.noise(row, row) = p->sigma[q] * p->sigma[q] + floor * floor;
    if (q == 1 || q == 2) {
      const int k = q - 1;  // G's row: pitch, roll
      c.residual[row] += G(k, 0) * tx + G(k, 1) * ty;
      c.jacobian(row, kStateTiltX) += G(k, 0);
      c.jacobian(row, kStateTiltY) += G(k, 1);
      c.jacobian(row, kStateYaw) += dG_dyaw(k, 0) * tx + dG_dyaw(k, 1) * ty;
    } else if (q == 3) {
      const double dx = s[kStateX] - anchor_W.x(), dy = s[kStateY] - anchor_W.y();
      c.residual[row] += tx * dy - ty * dx;
      c.jacobian(row, kStateTiltX) += dy;
      c.jacobian(row, kStateTiltY) -= dx;
      c.jacobian(row, kStateX) -= ty;
      c.jacobian(row, kStateY) += tx;
    }
    ++row;
  }
  return c;
}

TerrainUpdateOutcome PoseEkf::updateTerrain(const TerrainModel& model) {
  if (pending_tilt_prior_) predict(0.0, Eigen::Vector3d::Zero(), 0.0);  // the new model's tilt prior first
  const Eigen::Vector2d xy = s_.head<2>();
  if (last_terrain_xy_ && (xy - *last_terrain_xy_).norm() < settings_.terrain_update_spacing_m)
    return TerrainUpdateOutcome::NotDue;
  const std::optional<TerrainConstraint> c = terrainConstraint(s_, model);
  if (!c) return TerrainUpdateOutcome::NotCovered;
  const Eigen::VectorXd y = -c->residual;  // the measurement is 0
  if (mahalanobis(y, c->jacobian, c->noise) > settings_.terrain_gate_chi2) return TerrainUpdateOutcome::Gated;
  update(y, c->jacobian, c->noise);
  last_terrain_xy_ = xy;
  return TerrainUpdateOutcome::Applied;
}

void PoseEkf::resetPosition(const Eigen::Vector3d& position_W, const Eigen::Matrix3d& covariance) {
  const Eigen::Matrix3d C = 0.5 * (covariance + covariance.transpose());
  if (!position_W.allFinite() || !C.allFinite() || Eigen::LLT<Eigen::Matrix3d>(C).info() != Eigen::Success)
    throw std::invalid_argument("PoseEkf::resetPosition: non-finite position or covariance not positive definite");
  s_.head<3>() = position_W;
  P_.topRows<3>().setZero();
  P_.leftCols<3>().setZero();
  P_.topLeftCorner<3, 3>() = C;
  last_terrain_xy_.reset();
}

double PoseEkf::updatePose(const Eigen::Isometry3d& T_W_B, const Matrix6d& covariance) {
  if (!covariance.allFinite()) throw std::invalid_argument("PoseEkf::updatePose: non-finite covariance");
  const Vector6d m = stateFromPose(T_W_B);
  Eigen::VectorXd y = m - s_.head<6>();
  for (int i = kStateYaw; i <= kStateRoll; ++i) y[i] = wrapAngle(y[i]);
  Matrix6d R = 0.5 * (covariance + covariance.transpose());
  const double t2 = settings_.icp_min_translation_sigma_m * settings_.icp_min_translation_sigma_m;
  const double r2 = settings_.icp_min_rotation_sigma_rad * settings_.icp_min_rotation_sigma_rad;
  for (int i = 0; i < 3; ++i) R(i, i) += t2;
  for (int i = 3; i < 6; ++i) R(i, i) += r2;
  return update(y, Eigen::MatrixXd::Identity(6, kEkfStateSize), R);
}

}  // namespace tilam

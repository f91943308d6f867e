#include "tilam/drivers/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "noise.h"
#include "tilam/core/rotation.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/robot_on_terrain.h"

namespace tilam::sim {
namespace {

constexpr double kTable_m = 0.01;  // grid of the s -> 3D distance table
constexpr double kSpacingSlack_m = 1e-9;

Status requireRange(const char* what, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    return Error(std::string(what) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], is " +
                 std::to_string(value));
  return Status::ok();
}

Status requirePositive(const char* what, double value, double hi) {
  if (!std::isfinite(value) || !(value > 0.0) || value > hi)
    return Error(std::string(what) + " must be in (0, " + std::to_string(hi) + "], is " + std::to_string(value));
  return Status::ok();
}

// The sensors as recorded: sigmas times noise_scale.
LaserSensor scaledLaser(const SimulatorConfig& c) {
  LaserSensor laser = c.laser;
  laser.range_noise_m *= c.noise_scale;
  return laser;
}

ImuSensor scaledImu(const SimulatorConfig& c) {
  ImuSensor imu = c.imu;
  imu.attitude_noise_rad *= c.noise_scale;
  imu.rate_noise_rad_s *= c.noise_scale;
  imu.rate_bias_rad_s *= c.noise_scale;
  return imu;
}

OdometrySensor scaledOdometry(const SimulatorConfig& c) {
  OdometrySensor odometry = c.odometry;
  odometry.speed_noise_m_s *= c.noise_scale;
  odometry.slip_fraction *= c.noise_scale;
  return odometry;
}

// A trapezoidal speed profile over `distance` (cruise v, acceleration a), triangular when too short.
struct Profile {
  double distance;
  double a;
  double t_ramp;  // acceleration time
  double v_peak;
  double duration;

  Profile(double distance_m, double v, double a_m_s2) : distance(distance_m), a(a_m_s2) {
    if (distance >= v * v / a) {
      t_ramp = v / a;
      v_peak = v;
      duration = distance / v + v / a;
    } else {
      t_ramp = std::sqrt(distance / a);
      v_peak = a * t_ramp;
      duration = 2.0 * t_ramp;
    }
  }

  // Distance travelled after tau seconds; the speed then.
  double at(double tau, double* speed) const {
    tau = std::clamp(tau, 0.0, duration);
    if (tau < t_ramp) {
      *speed = a * tau;
      return 0.5 * a * tau * tau;
    }
    const double t_brake = duration - t_ramp;
    if (tau <= t_brake) {
      *speed = v_peak;
      return 0.5 * a * t_ramp * t_ramp + v_peak * (tau - t_ramp);
    }
    const double rest = duration - tau;
    *speed = a * rest;
    return distance - 0.5 * a * rest * rest;
  }

  // The inverse of at(): the first time the distance reaches d.
  double timeAt(double d) const {
    d = std::clamp(d, 0.0, distance);
    const double d_ramp = 0.5 * a * t_ramp * t_ramp;
    if (d <= d_ramp) return std::sqrt(2.0 * d / a);
    if (d <= distance - d_ramp) return t_ramp + (d - d_ramp) / v_peak;
    return duration - std::sqrt(std::max(0.0, 2.0 * (distance - d) / a));
  }
};

}  // namespace

RobotGeometry defaultSimulatedRobot() {
  RobotGeometry robot;
  robot.footprint_length_m = 0.15;
  robot.footprint_width_m = 0.38;
  robot.T_B_L = Eigen::Isometry3d::Identity();
  robot.T_B_L.translation() = Eigen::Vector3d(0.075, 0.0, 0.5);
  return robot;
}

Status SimulatorConfig::validate() const {
  TILAM_RETURN_IF_ERROR(requirePositive("path_length_m", path_length_m, 10000.0));
  TILAM_RETURN_IF_ERROR(requireRange("path_start_heading_deg", path_start_heading_deg, -360.0, 360.0));
  TILAM_RETURN_IF_ERROR(requireRange("path_turn_deg", path_turn_deg, -80.0, 80.0));
  TILAM_RETURN_IF_ERROR(requireRange("path_tracking_error_m", path_tracking_error_m, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requirePositive("path_tracking_wavelength_m", path_tracking_wavelength_m, 10000.0));
  TILAM_RETURN_IF_ERROR(requirePositive("waypoint_spacing_m", waypoint_spacing_m, path_length_m));
  TILAM_RETURN_IF_ERROR(requirePositive("scan_spacing_m", scan_spacing_m, 10000.0));
  TILAM_RETURN_IF_ERROR(requirePositive("speed_m_s", speed_m_s, 10.0));
  TILAM_RETURN_IF_ERROR(requirePositive("acceleration_m_s2", acceleration_m_s2, 100.0));
  if (num_markers < 0 || num_markers > 100000)
    return Error("num_markers must be in [0, 100000], is " + std::to_string(num_markers));
  TILAM_RETURN_IF_ERROR(requireRange("noise_scale", noise_scale, 0.0, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("laser_dropout_probability", laser_dropout_probability, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requireRange("laser_intensity_noise", laser_intensity_noise, 0.0, 255.0));
  TILAM_RETURN_IF_ERROR(requirePositive("slip_correlation_time_s", slip_correlation_time_s, 1e6));
  TILAM_RETURN_IF_ERROR(slope_slip.validate());
  // The driven path must stay a regular curve: |d kappa| < 1/2 and |d'| < 1/2.
  const double max_curvature = PlannedPath(path_length_m, 0.0, path_turn_deg * kDegToRad).maxCurvature();
  const double max_deviation_slope =
      path_tracking_error_m * (M_PI / path_length_m + 2.0 * M_PI / path_tracking_wavelength_m);
  if (path_tracking_error_m * max_curvature >= 0.5 || max_deviation_slope >= 0.5)
    return Error("path_tracking_error_m " + std::to_string(path_tracking_error_m) +
                 " is too large for the path's curvature or the tracking wavelength");
  TILAM_RETURN_IF_ERROR(world.validate());
  if (Status s = robot.validate(); !s) return s.error().withContext("robot");
  TILAM_RETURN_IF_ERROR(scaledLaser(*this).validate());
  TILAM_RETURN_IF_ERROR(scaledImu(*this).validate());
  TILAM_RETURN_IF_ERROR(scaledOdometry(*this).validate());
  return Status::ok();
}

std::vector<std::string> scenarioNames() { return {"paper", "paper-tilam"}; }

Result<SimulatorConfig> scenarioConfig(std::string_view name, std::uint64_t seed) {
  SimulatorConfig config;
  config.seed = seed;
  config.scenario = std::string(name);
  // The paper's site (§4.1): defaults of SimulatorConfig, WorldConfig and the sensor structs.
  if (name == "paper") {
    config.scan_spacing_m = 3.0;
  } else if (name == "paper-tilam") {
    config.scan_spacing_m = 6.0;
  } else {
    std::string valid;
    for (const std::string& n : scenarioNames()) valid += (valid.empty() ? "" : ", ") + n;
    return Error("unknown scenario '" + std::string(name) + "'; valid scenarios: " + valid);
  }
  return config;
}

// ---------------------------------------------------------------------------------------------------------
// Simulator

Simulator::Simulator(const SimulatorConfig& config, PlannedPath path, World world)
    : config_(config), world_(std::move(world)), path_(std::move(path)) {}

Result<Simulator> Simulator::create(const SimulatorConfig& config) {
  if (Status s = config.validate(); !s) return s.error().withContext("simulator config");
  PlannedPath path(config.path_length_m, config.path_start_heading_deg * kDegToRad, config.path_turn_deg * kDegToRad);
  Result<World> world = generateWorld(config.world, config.seed, path.waypoints(0.1));
  if (!world) return world.error().withContext("simulator world");
  Simulator sim(config, std::move(path), std::move(world).value());
  sim.tracking_phase_rad_ = 2.0 * M_PI * detail::CounterNoise(config.seed, detail::Stream::PathTracking).uniform(0);

  // s -> 3D distance driven by the base origin (chords on a 1 cm grid).
  const auto cells = static_cast<std::size_t>(std::max(1.0, std::ceil(config.path_length_m / kTable_m)));
  sim.table_s_m_.resize(cells + 1);
  sim.table_sigma_m_.resize(cells + 1);
  Eigen::Vector3d previous = sim.poseAtS(0.0).translation();
  for (std::size_t i = 0; i <= cells; ++i) {
    const double s = config.path_length_m * static_cast<double>(i) / static_cast<double>(cells);
    const Eigen::Vector3d p = sim.poseAtS(s).translation();
    sim.table_s_m_[i] = s;
    sim.table_sigma_m_[i] = i == 0 ? 0.0 : sim.table_sigma_m_[i - 1] + (p - previous).norm();
    previous = p;
  }

  // Timeline: scan, drive, scan, ..., drive to the end, stand until the next IMU tick.
  sim.scan_duration_s_ = scanDuration(config.laser);
  const int last_stop = static_cast<int>(std::floor((config.path_length_m + kSpacingSlack_m) / config.scan_spacing_m));
  double t = 0.0;
  auto drive = [&](double sigma0, double sigma1) {
    const Profile profile(sigma1 - sigma0, config.speed_m_s, config.acceleration_m_s2);
    sim.phases_.push_back({t, t + profile.duration, sigma0, sigma1});
    t += profile.duration;
  };
  for (int k = 0; k <= last_stop; ++k) {
    const double sigma = sim.sigmaFromS(std::min(k * config.scan_spacing_m, config.path_length_m));
    sim.scan_phase_.push_back(static_cast<int>(sim.phases_.size()));
    sim.phases_.push_back({t, t + sim.scan_duration_s_, sigma, sigma});
    t += sim.scan_duration_s_;
    const double next_s = k < last_stop ? (k + 1) * config.scan_spacing_m : config.path_length_m;
    if (next_s > k * config.scan_spacing_m + kSpacingSlack_m)
      drive(sigma, sim.sigmaFromS(std::min(next_s, config.path_length_m)));
  }
  const double rate = config.imu.rate_hz;
  sim.end_time_s_ = std::ceil(t * rate - 1e-9) / rate;
  if (sim.end_time_s_ > t) {
    const double sigma_end = sim.phases_.back().sigma1_m;
    sim.phases_.push_back({t, sim.end_time_s_, sigma_end, sigma_end});
  }
  return sim;
}

std::vector<double> Simulator::scanTimes() const {
  std::vector<double> times;
  for (int phase : scan_phase_) times.push_back(phases_[static_cast<std::size_t>(phase)].t0_s);
  return times;
}

// Lateral tracking error d(s) = E sin(pi s / L) sin(2 pi s / lambda + phase): zero at both ends.
Eigen::Vector2d Simulator::drivenPosition(double s_m) const {
  const double L = config_.path_length_m;
  const double s = std::clamp(s_m, 0.0, L);
  const double d = config_.path_tracking_error_m * std::sin(M_PI * s / L) *
                   std::sin(2.0 * M_PI * s / config_.path_tracking_wavelength_m + tracking_phase_rad_);
  const double psi = path_.heading(s);
  return path_.position(s) + d * Eigen::Vector2d(-std::sin(psi), std::cos(psi));
}

// Tangent of P(s) + d(s) n(s): (1 - d kappa) t + d' n, so heading = psi + atan2(d', 1 - d kappa).
double Simulator::drivenHeading(double s_m) const {
  const double L = config_.path_length_m, lambda = config_.path_tracking_wavelength_m;
  const double s = std::clamp(s_m, 0.0, L);
  const double E = config_.path_tracking_error_m;
  const double a = M_PI * s / L, b = 2.0 * M_PI * s / lambda + tracking_phase_rad_;
  const double d = E * std::sin(a) * std::sin(b);
  const double d_prime = E * (M_PI / L * std::cos(a) * std::sin(b) + 2.0 * M_PI / lambda * std::sin(a) * std::cos(b));
  return wrapAngle(path_.heading(s) + std::atan2(d_prime, 1.0 - d * path_.curvature(s)));
}

Eigen::Isometry3d Simulator::poseAtS(double s_m) const {
  const Eigen::Vector2d p = drivenPosition(s_m);
  return poseOnTerrain(world_, config_.robot, p.x(), p.y(), drivenHeading(s_m));
}

double Simulator::sigmaFromS(double s_m) const {
  const double s = std::clamp(s_m, 0.0, config_.path_length_m);
  const auto it = std::upper_bound(table_s_m_.begin(), table_s_m_.end(), s);
  if (it == table_s_m_.end()) return table_sigma_m_.back();
  const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - table_s_m_.begin()));
  const double u = (s - table_s_m_[i - 1]) / (table_s_m_[i] - table_s_m_[i - 1]);
  return table_sigma_m_[i - 1] + u * (table_sigma_m_[i] - table_sigma_m_[i - 1]);
}

double Simulator::sFromSigma(double sigma_m) const {
  const double sigma = std::clamp(sigma_m, 0.0, table_sigma_m_.back());
  const auto it = std::upper_bound(table_sigma_m_.begin(), table_sigma_m_.end(), sigma);
  if (it == table_sigma_m_.end()) return table_s_m_.back();
  const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - table_sigma_m_.begin()));
  const double u = (sigma - table_sigma_m_[i - 1]) / (table_sigma_m_[i] - table_sigma_m_[i - 1]);
  return table_s_m_[i - 1] + u * (table_s_m_[i] - table_s_m_[i - 1]);
}

double Simulator::sigmaAt(double t_s, double* speed_m_s) const {
  const double t = std::clamp(t_s, 0.0, end_time_s_);
  auto it = std::upper_bound(phases_.begin(), phases_.end(), t, [](double v, const Phase& p) { return v < p.t0_s; });
  const Phase& phase = it == phases_.begin() ? phases_.front() : *std::prev(it);
  double speed = 0.0;
  double sigma = phase.sigma0_m;
  if (phase.sigma1_m > phase.sigma0_m) {
    const Profile profile(phase.sigma1_m - phase.sigma0_m, config_.speed_m_s, config_.acceleration_m_s2);
    sigma = phase.sigma0_m + profile.at(t - phase.t0_s, &speed);
  }
  if (speed_m_s) *speed_m_s = speed;
  return sigma;
}

double Simulator::timeAtSigma(double sigma_m) const {
  for (const Phase& phase : phases_) {
    if (phase.sigma1_m > phase.sigma0_m && sigma_m <= phase.sigma1_m) {
      const Profile profile(phase.sigma1_m - phase.sigma0_m, config_.speed_m_s, config_.acceleration_m_s2);
      return phase.t0_s + profile.timeAt(sigma_m - phase.sigma0_m);
    }
    if (sigma_m <= phase.sigma0_m) return phase.t0_s;
  }
  return end_time_s_;
}

Eigen::Isometry3d Simulator::truePose(double t_s) const { return poseAtS(pathDistance(t_s)); }

double Simulator::trueSpeed(double t_s) const {
  double speed = 0.0;
  sigmaAt(t_s, &speed);
  return speed;
}

double Simulator::pathDistance(double t_s) const { return sFromSigma(sigmaAt(t_s, nullptr)); }

Result<Session> Simulator::run(const ProgressCallback& progress) const {
  const SimulatorConfig& c = config_;
  const LaserSensor laser = scaledLaser(c);
  const ImuSensor imu = scaledImu(c);
  const OdometrySensor odometry = scaledOdometry(c);
  const std::size_t num_scans = scan_phase_.size();
  auto cancelled = [](const std::string& where) { return Error("simulation cancelled " + where); };

  if (!reportProgress(progress, 0.0, "trajectory")) return cancelled("before the trajectory");
  Session session;
  SessionManifest& m = session.manifest;
  m.name = "sim-" + c.scenario + "-" + std::to_string(c.seed);
  m.source.generator = "tilam simulate";
  m.source.scenario = c.scenario;
  m.source.seed = c.seed;
  m.source.conditions = SimulatedConditions{c.world.relief, toString(c.slip_model)};
  m.robot = c.robot;
  m.laser = laser;
  m.imu = imu;
  m.odometry = odometry;
  m.nominal_speed_m_s = c.speed_m_s;
  m.planned_path_W = path_.waypoints(c.waypoint_spacing_m);
  m.has_imu = m.has_odometry = m.has_ground_truth = m.has_markers = true;

  // Ground truth and IMU at the IMU rate.
  const double imu_dt = 1.0 / imu.rate_hz;
  const auto imu_ticks = static_cast<std::size_t>(std::llround(end_time_s_ * imu.rate_hz));
  const detail::CounterNoise attitude_noise(c.seed, detail::Stream::ImuAttitude);
  const detail::CounterNoise rate_noise(c.seed, detail::Stream::ImuRate);
  const detail::CounterNoise bias_noise(c.seed, detail::Stream::ImuBias);
  const Eigen::Vector3d bias =
      imu.rate_bias_rad_s * Eigen::Vector3d(bias_noise.gaussian(0), bias_noise.gaussian(1), bias_noise.gaussian(2));
  session.ground_truth.reserve(imu_ticks + 1);
  session.imu.reserve(imu_ticks + 1);
  for (std::size_t k = 0; k <= imu_ticks; ++k) {
    const double t = static_cast<double>(k) / imu.rate_hz;
    const Eigen::Isometry3d T_W_B = truePose(t);
    session.ground_truth.push_back({t, T_W_B});
    // Mean body rate over the last interval: R_k = R_{k-1} exp([w] dt) (0 at k = 0, where the robot stands).
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    if (k > 0) {
      const Eigen::AngleAxisd delta(session.ground_truth[k - 1].T_W_B.linear().transpose() * T_W_B.linear());
      w = delta.angle() * delta.axis() / imu_dt;
    }
    ImuSample sample;
    sample.t_s = t;
    const EulerZYX truth = eulerFromRotation(T_W_B.linear());
    sample.attitude.yaw_rad = wrapAngle(truth.yaw_rad + imu.attitude_noise_rad * attitude_noise.gaussian(k, 0));
    sample.attitude.pitch_rad = truth.pitch_rad + imu.attitude_noise_rad * attitude_noise.gaussian(k, 1);
    sample.attitude.roll_rad = wrapAngle(truth.roll_rad + imu.attitude_noise_rad * attitude_noise.gaussian(k, 2));
    for (int axis = 0; axis < 3; ++axis)
      sample.rate_B_rad_s[axis] =
          w[axis] + bias[axis] + imu.rate_noise_rad_s * rate_noise.gaussian(k, static_cast<std::uint64_t>(axis));
    session.imu.push_back(sample);
  }

  // Encoders: true speed times (1 + slip), slip a first-order Gauss-Markov process, under the grade's slip for
  // the slope model; exactly 0 when standing.
  const double odo_dt = 1.0 / odometry.rate_hz;
  const auto odo_ticks = static_cast<std::size_t>(std::floor(end_time_s_ * odometry.rate_hz + 1e-9));
  const detail::CounterNoise slip_noise(c.seed, detail::Stream::OdometrySlip);
  const detail::CounterNoise speed_noise(c.seed, detail::Stream::OdometrySpeed);
  const double phi = std::exp(-odo_dt / c.slip_correlation_time_s);
  double slip = odometry.slip_fraction * slip_noise.gaussian(0);
  session.odometry.reserve(odo_ticks + 1);
  for (std::size_t j = 0; j <= odo_ticks; ++j) {
    const double t = static_cast<double>(j) / odometry.rate_hz;
    if (j > 0) slip = phi * slip + odometry.slip_fraction * std::sqrt(1.0 - phi * phi) * slip_noise.gaussian(j);
    const double v = trueSpeed(t);
    double grade_slip = 0.0;
    if (c.slip_model == SlipModel::Slope && v > 0.0) {
      const double climb = std::asin(std::clamp(truePose(t).linear()(2, 0), -1.0, 1.0));  // x_B's rise
      grade_slip = slopeSlip(c.slope_slip, climb, odometry.slip_fraction);
    }
    const double reported =
        v > 0.0 ? encoderSpeed(v, grade_slip, slip) + odometry.speed_noise_m_s * speed_noise.gaussian(j) : 0.0;
    session.odometry.push_back({t, reported});
  }

  // Markers where the robot reaches i * L / N.
  for (int i = 1; i <= c.num_markers; ++i) {
    const double s = c.path_length_m * i / c.num_markers;
    const double t = timeAtSigma(sigmaFromS(s));
    session.markers.push_back({t, truePose(t).translation()});
  }

  // Scans.
  const LaserReturnModel model{c.laser_dropout_probability, c.laser_intensity_noise * c.noise_scale};
  for (std::size_t k = 0; k < num_scans; ++k) {
    const std::string step = "scan " + std::to_string(k + 1) + " of " + std::to_string(num_scans);
    if (!reportProgress(progress, static_cast<double>(k) / static_cast<double>(num_scans), step))
      return cancelled("before " + step);
    const Phase& phase = phases_[static_cast<std::size_t>(scan_phase_[k])];
    const Eigen::Isometry3d T_W_L = truePose(phase.t0_s) * c.robot.T_B_L;
    Scan scan = simulateScan(world_, laser, model, T_W_L, c.seed, static_cast<int>(k));
    ScanRecord record;
    record.index = static_cast<int>(k);
    record.t_s = phase.t0_s;
    record.duration_s = phase.t1_s - phase.t0_s;
    record.num_points = scan.cloud_L.size();
    m.scans.push_back(record);
    session.scans.push_back(std::move(scan));
  }
  if (!reportProgress(progress, 1.0, "done")) return cancelled("at the end");
  return session;
}

Result<Session> simulate(const SimulatorConfig& config, const ProgressCallback& progress) {
  Result<Simulator> simulator = Simulator::create(config);
  if (!simulator) return simulator.error();
  return simulator->run(progress);
}

}  // namespace tilam::sim

#pragma once
// The simulator (docs/method.md §Simulator): a virtual robot that drives stop-scan-go along a planned path over a
// generated outdoor world and records a complete tilam::Session with ground truth. Deterministic: the same
// config gives bit-identical sessions, whatever the number of threads.
//
// The run, on the session clock (t = 0 at the start of the first scan):
//   * Distances along the path are horizontal (x-y) arc lengths of the planned path. The robot scans at
//     s = k * scan_spacing_m for every k with s <= path_length_m (to 1e-9 m): the final position gets a scan
//     only when the path length is a whole number of spacings. paper: 3 m -> 0, 3, 6, 9, 12, 15 m (6 scans:
//     the baseline's stops, of which TILAM uses 0, 6 and 12 m); paper-tilam: 6 m -> scans at 0, 6, 12 m
//     (3 scans, 2 ICP matches), then it drives on to 15 m.
//   * It stands still for each scan (scanDuration(laser) seconds), then drives to the next stop with a
//     trapezoidal speed profile (acceleration_m_s2, cruise speed_m_s, measured over ground in 3D, i.e. what
//     the wheels and encoders see), and after the last scan to the end of the path, where the run ends at
//     the first IMU tick at or after arrival.
//   * The driven path follows the planned one with a small smooth lateral tracking error (zero at both ends);
//     the robot's heading is the driven path's tangent and its attitude comes from poseOnTerrain.
//   * Ground truth at the IMU rate over the whole run; markers at s = i * length / num_markers,
//     i = 1..num_markers, each with the time the robot reaches it and its true base position.
//
// The sensors (sigmas from the sensor structs times noise_scale):
//   * IMU at imu.rate_hz, t_k = k / rate: attitude = the true yaw, pitch, roll + white Gaussian noise;
//     rates = the mean true body rate over the last interval, log(R_{k-1}^T R_k) / dt (so that
//     R_k = R_{k-1} exp([w_k] dt) exactly; 0 at k = 0), + a constant per-axis bias drawn from the seed
//     + white noise.
//   * Encoders at odometry.rate_hz: the true forward speed at t_j times (1 + slip) + white noise, slip a
//     first-order Gauss-Markov process (stationary sigma slip_fraction, time constant
//     slip_correlation_time_s); with slip_model Slope also the grade's slip of wheel_slip.h at the true pose's
//     climb angle; exactly 0 while the robot stands.
//   * Laser: simulateScan (laser.h) at each stop, from T_W_B * T_B_L, seeded with (seed, scan index).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/core/robot.h"
#include "tilam/core/session.h"
#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/wheel_slip.h"
#include "tilam/drivers/sim/world.h"
#include "tilam/drivers/sim/world_generator.h"

namespace tilam::sim {

/// The simulated robot: footprint 0.15 m x 0.38 m (paper, Pioneer 3-DX), laser mirror centre 0.5 m above
/// the base and 0.075 m ahead of the rear axle, axes parallel to the base (paper: x_L || x_B, z_L || z_B).
RobotGeometry defaultSimulatedRobot();

/// Everything a simulation needs. Sensor noises are the sensor structs' sigmas times noise_scale; the
/// manifest records the scaled values (the sensor the session was recorded with).
struct SimulatorConfig {
  std::uint64_t seed = 1;           ///< world, tracking error and all sensor noise
  std::string scenario = "custom";  ///< recorded in the manifest's source

  // Path and motion.
  double path_length_m = 15.0;              ///< horizontal arc length of the planned path
  double path_start_heading_deg = 0.0;      ///< heading at the start (and end), counter-clockwise from +x
  double path_turn_deg = 25.0;              ///< largest heading change of the arch (see PlannedPath)
  double path_tracking_error_m = 0.03;      ///< amplitude of the driven path's lateral deviation from the plan
  double path_tracking_wavelength_m = 5.0;  ///< wavelength of that deviation
  double waypoint_spacing_m = 0.25;         ///< spacing of manifest.planned_path_W
  double scan_spacing_m = 6.0;              ///< path distance between stop-and-scan positions
  double speed_m_s = 0.1;                   ///< cruise speed over ground
  double acceleration_m_s2 = 0.5;           ///< acceleration and braking
  int num_markers = 12;                     ///< ground-truth markers along the path

  // World.
  WorldConfig world;

  // Robot and sensors.
  RobotGeometry robot = defaultSimulatedRobot();
  LaserSensor laser;
  ImuSensor imu;
  OdometrySensor odometry;
  double noise_scale = 1.0;                    ///< multiplies every sensor noise sigma (0: noise-free)
  double laser_dropout_probability = 0.002;    ///< chance a beam with a return reports none (not scaled)
  double laser_intensity_noise = 3.0;          ///< 1-sigma intensity noise, sensor units
  double slip_correlation_time_s = 20.0;       ///< time constant of the Gauss-Markov wheel slip
  SlipModel slip_model = SlipModel::Constant;  ///< Slope: the slip also grows with the grade (wheel_slip.h)
  SlopeSlipLaw slope_slip;                     ///< the soil of SlipModel::Slope

  /// What is wrong with the config, naming the field; ok when valid.
  [[nodiscard]] Status validate() const;
};

/// The scenario names scenarioConfig accepts: "paper", "paper-tilam".
std::vector<std::string> scenarioNames();

/// A named scenario with the given seed. "paper": the paper's experiment (§4.1) -- a ~10 deg grassy incline
/// with hills (slopes 5-15 deg along the path), 16 trees, a 15 m arch-shaped path inside about
/// 15 m x 10 m, 0.1 m/s, IMU 10 Hz, a stop-and-scan every 3 m: the ICP-based SLAM baseline's stops, so that
/// both methods run on the same session (TILAM uses the scans about 6 m apart). "paper-tilam": the same
/// world, path and seed with a scan every 6 m only (the TILAM robot's own run). An Error listing the valid
/// names otherwise.
Result<SimulatorConfig> scenarioConfig(std::string_view name, std::uint64_t seed);

/// A prepared simulation: the world, the paths and the timeline of a config. Immutable; thread-safe.
class Simulator {
 public:
  /// Validates the config and builds the world and timeline; an Error when the config is invalid or the
  /// world cannot be generated.
  static Result<Simulator> create(const SimulatorConfig& config);

  const SimulatorConfig& config() const noexcept { return config_; }
  const World& world() const noexcept { return world_; }
  const PlannedPath& plannedPath() const noexcept { return path_; }

  /// Start times of the scans on the session clock, seconds.
  std::vector<double> scanTimes() const;
  /// Duration of one scan, seconds.
  double scanDuration_s() const noexcept { return scan_duration_s_; }
  /// End of the run (last ground-truth sample), seconds.
  double duration_s() const noexcept { return end_time_s_; }

  /// The true pose of the base at time t (clamped to [0, duration_s()]).
  Eigen::Isometry3d truePose(double t_s) const;
  /// The true forward speed of the base over ground at time t, m/s (0 while standing).
  double trueSpeed(double t_s) const;
  /// The planned-path distance s reached at time t, metres.
  double pathDistance(double t_s) const;

  /// The pose of the base at planned-path distance s on the driven path (clamped to the path), as truePose.
  Eigen::Isometry3d poseAtPathDistance(double s_m) const { return poseAtS(s_m); }
  /// The 3D distance over ground the base drives from the start to planned-path distance s, and back.
  double groundDistance(double s_m) const { return sigmaFromS(s_m); }
  double pathDistanceAtGround(double sigma_m) const { return sFromSigma(sigma_m); }

  /// Runs the whole simulation. Reports progress per scan; an Error when `progress` asks to stop.
  Result<Session> run(const ProgressCallback& progress = {}) const;

 private:
  // One piece of the timeline: standing (scanning or at the end) or driving between two stops.
  struct Phase {
    double t0_s = 0.0;
    double t1_s = 0.0;
    double sigma0_m = 0.0;  // 3D distance driven at t0
    double sigma1_m = 0.0;  // ... at t1 (equal while standing)
  };

  Simulator(const SimulatorConfig& config, PlannedPath path, World world);

  Eigen::Vector2d drivenPosition(double s_m) const;
  double drivenHeading(double s_m) const;
  double sigmaFromS(double s_m) const;
  double sFromSigma(double sigma_m) const;
  double sigmaAt(double t_s, double* speed_m_s) const;
  double timeAtSigma(double sigma_m) const;
  Eigen::Isometry3d poseAtS(double s_m) const;

  SimulatorConfig config_;
  World world_;
  PlannedPath path_;
  double tracking_phase_rad_ = 0.0;
  std::vector<double> table_s_m_;      // planned-path distance on a fine grid ...
  std::vector<double> table_sigma_m_;  // ... and the 3D distance driven by the base up to it
  std::vector<Phase> phases_;
  std::vector<int> scan_phase_;  // phase index of each scan
  double scan_duration_s_ = 0.0;
  double end_time_s_ = 0.0;
};

/// Simulator::create(config) and run(progress) in one call.
Result<Session> simulate(const SimulatorConfig& config, const ProgressCallback& progress = {});

}  // namespace tilam::sim

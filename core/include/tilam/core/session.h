#pragma once
// The session: one recorded or simulated run, the one data model on disk (docs/architecture.md §Formats).
// io/ reads and writes it; drivers/sim produces it; the pipeline consumes it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/core/robot.h"
#include "tilam/core/samples.h"
#include "tilam/core/scan.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// The current session format version written by this build; readers accept exactly this version.
inline constexpr int kSessionFormatVersion = 1;

/// The 2D laser on its turntable (SICK LMS200 defaults).
struct LaserSensor {
  std::string model = "SICK LMS200";
  ScanAngleConvention convention = ScanAngleConvention::PaperEquations;
  double range_min_m = 0.1;
  double range_max_m = 30.0;          ///< LMS200 mm mode: 8.18 m; cm mode: 80 m; we default to 30 m usable
  double range_resolution_m = 0.001;  ///< quantisation of reported ranges
  double range_noise_m = 0.01;        ///< 1-sigma range noise (LMS200 datasheet: ±15 mm systematic)
  double beam_min_deg = -50.0;        ///< lowest gamma of the fan that reaches the world
  double beam_max_deg = 30.0;         ///< highest gamma (paper: 80 deg vertical opening)
  double beam_step_deg = 0.5;         ///< angular resolution of the fan (LMS200: 0.25, 0.5 or 1 deg)
  double turntable_min_deg = 0.0;
  double turntable_max_deg = 180.0;  ///< paper: horizontal opening 180 deg
  double turntable_step_deg = 0.5;
  double line_rate_hz = 37.5;  ///< scan lines per second (LMS200 at 0.5 deg: 37.5 Hz)

  [[nodiscard]] Status validate() const;
};

/// The inertial unit (Crossbow NAV440 in the paper).
struct ImuSensor {
  std::string model = "Crossbow NAV440";
  double rate_hz = 10.0;
  double attitude_noise_rad = 0.0035;  ///< 1-sigma noise of roll/pitch/yaw (~0.2 deg)
  double rate_noise_rad_s = 0.002;     ///< 1-sigma white noise of body rates
  double rate_bias_rad_s = 0.001;      ///< 1-sigma of the constant per-axis rate bias

  [[nodiscard]] Status validate() const;
};

/// Wheel encoders.
struct OdometrySensor {
  std::string model = "wheel encoders";
  double rate_hz = 10.0;
  double speed_noise_m_s = 0.002;  ///< 1-sigma white noise of the reported forward speed
  double slip_fraction = 0.03;     ///< 1-sigma of the slowly varying wheel slip (fraction of true speed)

  [[nodiscard]] Status validate() const;
};

/// One scan of the session as listed in the manifest.
struct ScanRecord {
  int index = 0;
  double t_s = 0.0;         ///< start of the scan on the session clock
  double duration_s = 0.0;  ///< turntable sweep time; the robot stands still meanwhile
  std::string file;         ///< relative to the session directory, e.g. "scans/000.pcd"
  std::size_t num_points = 0;
};

/// The conditions a simulated session was made under beyond its scenario (tilam simulate --relief,
/// --slip-model; the slip's 1 sigma is odometry.slip_fraction). The pipeline never reads them: they describe the
/// world, which a robot does not know.
struct SimulatedConditions {
  double relief = 1.0;                  ///< the hills' slopes (and heights) relative to the scenario's
  std::string slip_model = "constant";  ///< "constant" or "slope" (wheel slip growing with the grade)
};

/// Where the session came from.
struct SessionSource {
  std::string generator;                          ///< e.g. "tilam simulate 0.1.0" or "tilam-robot 0.1.0"
  std::string scenario;                           ///< simulator scenario name, empty for real data
  std::uint64_t seed = 0;                         ///< simulator seed
  std::optional<SimulatedConditions> conditions;  ///< simulated sessions only
};

/// Everything in session.json.
struct SessionManifest {
  int format_version = kSessionFormatVersion;
  std::string name;
  SessionSource source;
  RobotGeometry robot;
  LaserSensor laser;
  ImuSensor imu;
  OdometrySensor odometry;
  double nominal_speed_m_s = 0.1;
  std::vector<Eigen::Vector2d> planned_path_W;  ///< waypoints in the world x-y plane, metres
  std::vector<ScanRecord> scans;
  bool has_imu = false;           ///< imu.csv present
  bool has_odometry = false;      ///< odom.csv present
  bool has_ground_truth = false;  ///< ground_truth.csv present (full trajectory)
  bool has_markers = false;       ///< markers.csv present

  [[nodiscard]] Status validate() const;
};

/// One scan with its data.
struct Scan {
  RawScan raw;         ///< empty when the source had points only
  PointCloud cloud_L;  ///< points in the laser frame; label holds the true class when known (simulator)
};

/// A whole session in memory.
struct Session {
  SessionManifest manifest;
  std::vector<Scan> scans;  ///< parallel to manifest.scans
  std::vector<ImuSample> imu;
  std::vector<OdometrySample> odometry;
  Trajectory ground_truth;
  std::vector<Marker> markers;
};

/// The base pose at the start of scan `index` from the ground-truth trajectory; empty when the session has
/// no ground truth covering that time. Throws std::out_of_range for a bad index.
std::optional<Eigen::Isometry3d> groundTruthScanPose(const Session& session, std::size_t index);

}  // namespace tilam

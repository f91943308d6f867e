#pragma once
// The simulated SICK LMS200 on its turntable (paper §2.1, eq. 1-3).

#include <cstdint>

#include <Eigen/Geometry>

#include "tilam/core/session.h"
#include "tilam/drivers/sim/world.h"

namespace tilam::sim {

/// Scan lines per 3D scan: turntable steps from turntable_min_deg to turntable_max_deg by turntable_step_deg,
/// both ends included when the range is a whole number of steps. Expects a valid `laser`.
int turntableLineCount(const LaserSensor& laser);
/// Beams per line: beam_min_deg to beam_max_deg by beam_step_deg, both ends included likewise.
int beamCount(const LaserSensor& laser);
/// One turntable sweep: turntableLineCount / line_rate_hz, seconds.
double scanDuration(const LaserSensor& laser);

/// What the laser reports besides the range (the range noise comes from LaserSensor::range_noise_m).
struct LaserReturnModel {
  double dropout_probability = 0.0;  ///< chance that a beam with a return reports none, in [0, 1]
  double intensity_noise = 3.0;      ///< 1-sigma of the intensity, sensor units (0..255)
};

/// Nominal reflectivity (sensor units, 0..255) of a surface class at normal incidence: grass 45, bark 110,
/// leaves 70, wall 160. The reported intensity is this times (0.4 + 0.6 |cos incidence|), plus noise,
/// rounded and clamped to [0, 255].
float nominalIntensity(SurfaceClass surface);

/// One 3D scan from the laser pose T_W_L. For each turntable step phi_i (line i, in order) and each beam
/// gamma_j (in fan order) the ray leaves the mirror centre along laserPointFromRaw(1, gamma_j, phi_i,
/// laser.convention) (in L), so the session's convention decides the geometry. The true range gets
/// Gaussian noise (range_noise_m) and is quantised to range_resolution_m (0: not quantised); a return
/// outside [range_min_m, range_max_m], no surface, or a dropout gives no measurement. cloud_L is
/// laserPointsFromRaw(raw) with label = Ground for terrain hits and NonGround for trunks, crowns and walls.
/// Noise is a hash of (seed, scan_index, ray index), so the scan is the same for any number of threads.
/// Rays run in parallel (TBB). Throws std::invalid_argument for an invalid `laser` or `model`.
Scan simulateScan(const World& world, const LaserSensor& laser, const LaserReturnModel& model,
                  const Eigen::Isometry3d& T_W_L, std::uint64_t seed, int scan_index);

}  // namespace tilam::sim

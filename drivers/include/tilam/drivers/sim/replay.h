#pragma once
// A recorded or simulated session played back as a robot delivers its measurements (tilam-robot --sim).

#include <cstddef>
#include <vector>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/session.h"

namespace tilam::sim {

/// One measurement of a session, by its position in the session's vectors.
struct SensorEvent {
  enum class Kind { Scan, Imu, Odometry, GroundTruth, Marker };
  double t_s = 0.0;  ///< when the robot has it: a sample's time, the end of a scan's sweep
  Kind kind = Kind::Imu;
  std::size_t index = 0;  ///< into session.scans / imu / odometry / ground_truth / markers
};

/// Every measurement of `session` in the order a robot delivers them: by time; a scan when its sweep ends,
/// before the samples of that instant; at equal times IMU before odometry (the pipeline's IMU sample then
/// waits for the encoder speed), ground truth and markers last. OnlinePipeline fed in this order gives
/// runPipeline's result.
std::vector<SensorEvent> arrivalOrder(const Session& session);

/// Hands one event of `session` to `pipeline`: a scan, an IMU or an odometry sample; ground truth and markers
/// are not its input (ok, nothing done). The pipeline's error when it refuses the measurement.
Status feed(OnlinePipeline& pipeline, const Session& session, const SensorEvent& event);

}  // namespace tilam::sim

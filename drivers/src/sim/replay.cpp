#include "tilam/drivers/sim/replay.h"

#include <algorithm>

namespace tilam::sim {

std::vector<SensorEvent> arrivalOrder(const Session& session) {
  using Kind = SensorEvent::Kind;
  std::vector<SensorEvent> events;
  events.reserve(session.scans.size() + session.imu.size() + session.odometry.size() + session.ground_truth.size() +
                 session.markers.size());
  for (std::size_t i = 0; i < session.scans.size() && i < session.manifest.scans.size(); ++i)
    events.push_back({session.manifest.scans[i].t_s + session.manifest.scans[i].duration_s, Kind::Scan, i});
  for (std::size_t i = 0; i < session.imu.size(); ++i) events.push_back({session.imu[i].t_s, Kind::Imu, i});
  for (std::size_t i = 0; i < session.odometry.size(); ++i)
    events.push_back({session.odometry[i].t_s, Kind::Odometry, i});
  for (std::size_t i = 0; i < session.ground_truth.size(); ++i)
    events.push_back({session.ground_truth[i].t_s, Kind::GroundTruth, i});
  for (std::size_t i = 0; i < session.markers.size(); ++i) events.push_back({session.markers[i].t_s, Kind::Marker, i});
  std::stable_sort(events.begin(), events.end(), [](const SensorEvent& a, const SensorEvent& b) {
    return a.t_s != b.t_s ? a.t_s < b.t_s : a.kind < b.kind;
  });
  return events;
}

Status feed(OnlinePipeline& pipeline, const Session& session, const SensorEvent& event) {
  switch (event.kind) {
    case SensorEvent::Kind::Scan:
      return pipeline.addScan(session.manifest.scans[event.index], session.scans[event.index]);
    case SensorEvent::Kind::Imu:
      return pipeline.addImu(session.imu[event.index]);
    case SensorEvent::Kind::Odometry:
      return pipeline.addOdometry(session.odometry[event.index]);
    case SensorEvent::Kind::GroundTruth:
    case SensorEvent::Kind::Marker:
      break;
  }
  return Status::ok();
}

}  // namespace tilam::sim

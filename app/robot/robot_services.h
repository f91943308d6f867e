#pragma once
// tilam-robot's services (docs/architecture.md §Live monitoring): "Scan now" and "Merge now" as Foxglove service
// calls. The pipeline runs on the robot's main thread; the server thread only queues a call, and the main loop
// answers it between two measurements (RobotServices::poll), through the call's responder.
//
//   /tilam/scan_now   request {}  ->  {"message": str, "next_scan": int, "eta_s": number}
//   /tilam/merge_now  request {}  ->  {"message": str, "scan": int, "accepted": bool, "rmse_m": number,
//                                      "inliers": int, "reason": str}
// Both take "{}" or an empty payload; a refusal is a serviceCallFailure whose message says why. The schemas use
// only what Foxglove's viewers parse (one "type" string per property); a value the robot does not know is left
// out of the response, never null: next_scan and eta_s when the source does not know its next scan (the devices),
// rmse_m when the registration had no inliers.

#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/live/live_server.h"

namespace tilam::robot {

/// The robot's next planned scan, when the source knows it (the simulator's manifest).
struct NextScan {
  int index = 0;
  double eta_s = 0.0;  ///< wall-clock seconds until its sweep ends (at the playback speed)
};

/// The /tilam/scan_now response (JSON text): next_scan and eta_s when `next` is known.
std::string scanNowResponse(const std::optional<NextScan>& next);
/// The /tilam/merge_now response (JSON text) of a registration that ran; rmse_m only when it had inliers.
std::string mergeNowResponse(const MergeOutcome& merge);

/// The queue between the server thread and the main loop. Thread-safe.
class RobotServices {
 public:
  enum class Kind { ScanNow, MergeNow };

  /// Advertises both services on `server`.
  explicit RobotServices(live::LiveServer& server);

  /// What the main loop knows when it answers.
  struct Context {
    OnlinePipeline& pipeline;
    std::string state;                                   ///< "running", "finished", "stopped", "failed"
    std::function<std::optional<NextScan>()> next_scan;  ///< the next scan not yet fed, if known
    std::function<void()> on_scan_now = {};              ///< the source takes a scan now (the capture), if it can
  };
  /// On the main thread: answers every queued call. Returns true when a merge changed the map (to republish).
  bool poll(const Context& context);
  /// Refuses queued and later calls with `reason` (shutting down). Idempotent.
  void close(const std::string& reason);

  std::size_t scanRequests() const;   ///< scan_now calls granted
  std::size_t mergeRequests() const;  ///< merge_now calls that ran a registration

 private:
  struct Call {
    Kind kind;
    live::LiveServer::ServiceResponder reply;
  };
  void push(Kind kind, std::string_view request, live::LiveServer::ServiceResponder reply);

  mutable std::mutex mutex_;
  std::deque<Call> calls_;
  std::optional<std::string> closed_;
  std::size_t scan_requests_ = 0;
  std::size_t merge_requests_ = 0;
};

}  // namespace tilam::robot

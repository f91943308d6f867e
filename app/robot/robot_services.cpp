#include "robot/robot_services.h"

#include <cmath>
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "tilam/foxglove/topics.h"

namespace tilam::robot {
namespace {

// The schemas use only what Foxglove's viewers parse, as the JSON channels' (live_publisher.cpp): one "type"
// string per property, "properties" on every object; a value the robot does not know is left out, never null.
const nlohmann::json kEmptyRequestSchema = {
    {"type", "object"},
    {"description", "no fields: {} (an empty payload is accepted too; a request with fields is refused)"},
    {"properties", nlohmann::json::object()}};

live::ServiceSpec jsonService(const std::string& name, const std::string& type, const nlohmann::json& response) {
  return live::ServiceSpec{name,
                           type,
                           {"json", type + "Request", "jsonschema", kEmptyRequestSchema.dump()},
                           {"json", type + "Response", "jsonschema", response.dump()}};
}

std::string fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

}  // namespace

std::string scanNowResponse(const std::optional<NextScan>& next) {
  nlohmann::json j;
  if (next) {
    const bool eta_known = std::isfinite(next->eta_s);
    j["next_scan"] = next->index;
    if (eta_known) j["eta_s"] = next->eta_s;
    j["message"] = "scan " + std::to_string(next->index) + ", the robot's next stop" +
                   (eta_known ? " (in about " + fixed(next->eta_s, 1) + " s)" : std::string()) +
                   ", will be used whatever the scan spacing";
  } else {
    j["message"] = "the robot's next scan will be used whatever the scan spacing";
  }
  return j.dump();
}

std::string mergeNowResponse(const MergeOutcome& merge) {
  const RegistrationResult& r = merge.registration;
  const std::string scan = "scan " + std::to_string(merge.scan_index);
  const std::string message =
      r.accepted
          ? scan + " joined the map: ICP RMSE " + fixed(r.rms_m, 3) + " m over " + std::to_string(r.num_inliers) +
                " inliers; the EKF is not corrected (the scan lies in its past)"
          : scan + " was not merged: the ICP gate rejected it (" + r.rejection_reason + "); the map is unchanged";
  nlohmann::json j = {{"message", message},
                      {"scan", merge.scan_index},
                      {"accepted", r.accepted},
                      {"inliers", r.num_inliers},
                      {"reason", r.accepted ? "" : r.rejection_reason}};
  // No inliers, no RMSE (the registration reports 0 then); never null.
  if (r.num_inliers > 0 && std::isfinite(r.rms_m)) j["rmse_m"] = r.rms_m;
  return j.dump();
}

RobotServices::RobotServices(live::LiveServer& server) {
  const nlohmann::json scan_response = {
      {"type", "object"},
      {"properties",
       {{"message", {{"type", "string"}}},
        {"next_scan",
         {{"type", "integer"}, {"description", "index of the scan that will be used; absent when not known"}}},
        {"eta_s",
         {{"type", "number"}, {"description", "wall-clock seconds until it is taken; absent when not known"}}}}},
      {"required", {"message"}}};
  const nlohmann::json merge_response = {
      {"type", "object"},
      {"properties",
       {{"message", {{"type", "string"}}},
        {"scan", {{"type", "integer"}}},
        {"accepted", {{"type", "boolean"}}},
        {"rmse_m",
         {{"type", "number"}, {"description", "RMS distance of the ICP inliers; absent when there are none"}}},
        {"inliers", {{"type", "integer"}}},
        {"reason", {{"type", "string"}, {"description", "why the ICP gate rejected it; empty when accepted"}}}}},
      {"required", {"message", "scan", "accepted", "inliers", "reason"}}};
  server.addAsyncService(jsonService(foxglove::topics::kScanNowService, "tilam.ScanNow", scan_response),
                         [this](std::string_view request, live::LiveServer::ServiceResponder reply) {
                           push(Kind::ScanNow, request, std::move(reply));
                         });
  server.addAsyncService(jsonService(foxglove::topics::kMergeNowService, "tilam.MergeNow", merge_response),
                         [this](std::string_view request, live::LiveServer::ServiceResponder reply) {
                           push(Kind::MergeNow, request, std::move(reply));
                         });
}

void RobotServices::push(Kind kind, std::string_view request, live::LiveServer::ServiceResponder reply) {
  const std::string name =
      kind == Kind::ScanNow ? foxglove::topics::kScanNowService : foxglove::topics::kMergeNowService;
  if (!request.empty()) {
    const nlohmann::json j = nlohmann::json::parse(request, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.empty()) {
      reply(live::ServiceReply::failure(name + ": the request must be {} (or empty), got " +
                                        std::string(request.substr(0, 80))));
      return;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) {
    reply(live::ServiceReply::failure(name + ": " + *closed_));
    return;
  }
  calls_.push_back({kind, std::move(reply)});
}

bool RobotServices::poll(const Context& context) {
  std::deque<Call> calls;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    calls.swap(calls_);
  }
  bool merged = false;
  for (Call& call : calls) {
    if (call.kind == Kind::ScanNow) {
      if (context.state != "running") {
        call.reply(
            live::ServiceReply::failure("/tilam/scan_now: the run is over (" + context.state + "): no scan follows"));
        continue;
      }
      const std::optional<NextScan> next = context.next_scan ? context.next_scan() : std::nullopt;
      if (context.next_scan && !next) {
        call.reply(live::ServiceReply::failure("/tilam/scan_now: the robot has taken the last scan of its run"));
        continue;
      }
      context.pipeline.requestScan();
      if (context.on_scan_now) context.on_scan_now();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++scan_requests_;
      }
      call.reply(live::ServiceReply::success(scanNowResponse(next)));
      continue;
    }
    if (context.state == "failed") {
      call.reply(live::ServiceReply::failure("/tilam/merge_now: the pipeline stopped after an error"));
      continue;
    }
    Result<MergeOutcome> merge = context.pipeline.mergeLatest();
    if (!merge) {
      call.reply(live::ServiceReply::failure("/tilam/merge_now: " + merge.message()));
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++merge_requests_;
    }
    merged = merged || merge->registration.accepted;
    call.reply(live::ServiceReply::success(mergeNowResponse(*merge)));
  }
  return merged;
}

void RobotServices::close(const std::string& reason) {
  std::deque<Call> calls;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!closed_) closed_ = reason;
    calls.swap(calls_);
  }
  for (Call& call : calls) call.reply(live::ServiceReply::failure(reason));
}

std::size_t RobotServices::scanRequests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return scan_requests_;
}

std::size_t RobotServices::mergeRequests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return merge_requests_;
}

}  // namespace tilam::robot

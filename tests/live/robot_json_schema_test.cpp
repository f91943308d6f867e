// tilam-robot's JSON channels and services as a Foxglove viewer meets them: the robot's own publisher and
// services (app/robot, the library tilam_robot_live that tilam-robot runs) on a LiveServer over loopback
// (127.0.0.1, an ephemeral port), and a raw WebSocket client reading what the server advertises and sends.
// Every JSON schema it advertises (channels, and service requests and responses in both the current and the
// older form of advertiseServices) is inside the subset Foxglove's viewers parse (foxglove_json_schema.h), and
// every message kind on them fits the schema advertised for it: the status in each state, with and without its
// optional fields, IMU samples, and the service responses with and without their optional values.
// Every wait has a deadline that fails the test (a hang guard); nothing depends on timing beyond it.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "foxglove_json_schema.h"
#include "raw_websocket.h"
#include "robot/live_publisher.h"
#include "robot/robot_services.h"
#include "tilam/core/pipeline/pipeline.h"
#include "tilam/drivers/sim/replay.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/foxglove/topics.h"
#include "tilam/live/foxglove_protocol.h"
#include "tilam/live/live_server.h"

namespace tilam::live {
namespace {

using nlohmann::json;
using test::foxgloveSchemaProblems;
using test::joined;
using test::messageProblems;
using test::RawWebSocket;
using namespace std::chrono_literals;
namespace topics = foxglove::topics;

constexpr auto kDeadline = 10s;

// The paper scenario cut to 9 m (scans at 0, 3, 6 and 9 m: TILAM uses 0 and 6, so the newest scan is not in the
// map and merge_now registers it), with a coarse laser so that the pipeline runs in seconds.
const Session& shortSession() {
  static const Session session = [] {
    sim::SimulatorConfig config = sim::scenarioConfig("paper", 3).value();
    config.path_length_m = 9.0;
    config.laser.turntable_step_deg = 2.0;
    config.laser.beam_step_deg = 2.0;
    Result<Session> simulated = sim::simulate(config);
    if (!simulated) throw std::runtime_error(simulated.message());
    return std::move(simulated).value();
  }();
  return session;
}

// The robot's channels and services on a server, with one raw client that has read what the server advertised.
class RobotOnLoopback {
 public:
  struct ServiceSchemas {
    ServiceId id = 0;
    json request, response;
  };

  RobotOnLoopback(const SessionManifest& manifest, const std::string& record_dir) {
    LiveServerSettings settings;
    settings.port = 0;
    auto server = LiveServer::start(settings);
    if (!server) {
      error_ = server.message();
      return;
    }
    server_ = std::move(server).value();
    publisher_ = std::make_unique<robot::LivePublisher>(*server_, manifest, record_dir);
    services_ = std::make_unique<robot::RobotServices>(*server_);
    socket_ = RawWebSocket::connect(server_->port(), {});
    if (!socket_ || socket_->httpStatus() != 101) {
      error_ = "the raw client could not connect";
      return;
    }
    readAdvertisements();
  }
  ~RobotOnLoopback() {
    socket_.reset();
    if (server_) server_->stop();
  }

  const std::string& error() const { return error_; }
  robot::LivePublisher& publisher() { return *publisher_; }
  /// Topic -> schema of every channel advertised with encoding "json".
  const std::map<std::string, json>& jsonChannels() const { return json_channels_; }
  /// Name -> request and response schemas of every service advertised.
  const std::map<std::string, ServiceSchemas>& services() const { return services_advertised_; }
  /// Every place where an advertised JSON schema is outside the subset (or not a JSON schema at all).
  const std::vector<std::string>& schemaProblems() const { return schema_problems_; }
  std::size_t schemasChecked() const { return schemas_checked_; }

  /// Subscribes to the JSON channel `topic` (subscription id = its channel id) and waits until the server has it.
  bool subscribe(const std::string& topic) {
    const ChannelId id = channel_ids_.at(topic);
    if (!socket_->send(1, encodeSubscribe({{id, id}}))) return false;
    ++subscriptions_;
    const auto deadline = std::chrono::steady_clock::now() + kDeadline;
    for (;;) {
      std::size_t n = 0;
      for (const auto& c : server_->stats().clients) n += c.subscriptions;
      if (n == subscriptions_) return true;
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(2ms);
    }
  }

  /// The payload of the next message on `topic` (subscribed), as JSON; nothing after the deadline.
  std::optional<json> nextMessage(const std::string& topic) {
    const ChannelId id = channel_ids_.at(topic);
    for (;;) {
      const std::optional<test::RawFrame> frame = socket_->read(kDeadline);
      if (!frame) return std::nullopt;
      if (frame->opcode != 2) continue;
      Result<ServerMessage> m = decodeServerBinary(frame->payload);
      if (!m) continue;
      if (const auto* data = std::get_if<MessageData>(&*m); data != nullptr && data->subscription_id == id)
        return json::parse(data->payload);
    }
  }

  /// Calls `service` with "{}" and answers it as the robot's main loop does (RobotServices::poll with `context`,
  /// on a second thread while this one reads); the JSON response, or nothing on a failure or after the deadline
  /// (`failure` then says which).
  std::optional<json> call(const std::string& service, const robot::RobotServices::Context& context,
                           std::string& failure) {
    const ServiceSchemas& s = services_advertised_.at(service);
    const std::uint32_t call_id = ++calls_;
    if (!socket_->send(2, encodeCallService({s.id, call_id, "json", "{}"}))) {
      failure = "the call could not be sent";
      return std::nullopt;
    }
    std::atomic<bool> answered{false};
    std::thread main_loop([&] {
      while (!answered) {
        services_->poll(context);
        std::this_thread::sleep_for(1ms);
      }
    });
    std::optional<json> response;
    failure = "no reply within the deadline";
    for (;;) {
      const std::optional<test::RawFrame> frame = socket_->read(kDeadline);
      if (!frame) break;
      Result<ServerMessage> m =
          frame->opcode == 2 ? decodeServerBinary(frame->payload) : decodeServerText(frame->payload);
      if (!m) continue;
      if (const auto* r = std::get_if<ServiceCallResponse>(&*m); r != nullptr && r->call_id == call_id) {
        response = json::parse(r->payload);
        break;
      }
      if (const auto* f = std::get_if<ServiceCallFailure>(&*m); f != nullptr && f->call_id == call_id) {
        failure = "the robot refused: " + f->message;
        break;
      }
    }
    answered = true;
    main_loop.join();
    return response;
  }

 private:
  // One advertised schema: JSON-schema encoded (the message encoding is json), inside the subset.
  void checkSchema(const std::string& where, const json& schema_encoding, const json& schema) {
    ++schemas_checked_;
    if (schema_encoding != "jsonschema") {
      schema_problems_.push_back(where + ": schemaEncoding " + schema_encoding.dump() + ", expected \"jsonschema\"");
      return;
    }
    if (!schema.is_string()) {
      schema_problems_.push_back(where + ": the schema is not a string");
      return;
    }
    for (const std::string& p : foxgloveSchemaProblems(schema.get<std::string>()))
      schema_problems_.push_back(where + ": " + p);
  }

  void readAdvertisements() {
    bool channels = false, services = false;
    while (!channels || !services) {
      const std::optional<test::RawFrame> frame = socket_->read(kDeadline);
      if (!frame) {
        error_ = std::string("the server did not advertise its ") + (channels ? "services" : "channels");
        return;
      }
      if (frame->opcode != 1) continue;
      const json m = json::parse(frame->payload);
      if (m.value("op", "") == "advertise") {
        channels = true;
        for (const json& c : m.at("channels")) {
          if (c.value("encoding", "") != "json") continue;
          const std::string topic = c.at("topic");
          channel_ids_[topic] = c.at("id");
          checkSchema("channel " + topic, c.value("schemaEncoding", json()), c.value("schema", json()));
          json_channels_[topic] = json::parse(c.value("schema", "null"), nullptr, false);
        }
      } else if (m.value("op", "") == "advertiseServices") {
        services = true;
        for (const json& s : m.at("services")) {
          const std::string name = s.at("name");
          ServiceSchemas& schemas = services_advertised_[name];
          schemas.id = s.at("id");
          for (const char* side : {"request", "response"}) {
            const json& spec = s.at(side);
            if (spec.value("encoding", "") != "json") continue;
            const std::string where = "service " + name + " " + side;
            checkSchema(where, spec.value("schemaEncoding", json()), spec.value("schema", json()));
            // The older form (requestSchema, responseSchema), as viewers before the request/response objects read it.
            const std::string old_key = std::string(side) + "Schema";
            checkSchema(where + " (" + old_key + ")", "jsonschema", s.value(old_key, json()));
            if (s.value(old_key, json()) != spec.value("schema", json()))
              schema_problems_.push_back(where + ": " + old_key + " differs from " + side + ".schema");
            (std::string(side) == "request" ? schemas.request : schemas.response) =
                json::parse(spec.value("schema", "null"), nullptr, false);
          }
        }
      }
    }
  }

  std::string error_;
  std::unique_ptr<LiveServer> server_;
  std::unique_ptr<robot::LivePublisher> publisher_;
  std::unique_ptr<robot::RobotServices> services_;
  std::unique_ptr<RawWebSocket> socket_;
  std::map<std::string, ChannelId> channel_ids_;
  std::map<std::string, json> json_channels_;
  std::map<std::string, ServiceSchemas> services_advertised_;
  std::vector<std::string> schema_problems_;
  std::size_t schemas_checked_ = 0;
  std::size_t subscriptions_ = 0;
  std::uint32_t calls_ = 0;
};

// `message` fits the schema advertised for `topic`.
void expectFits(const RobotOnLoopback& robot, const std::string& topic, const json& message, const std::string& what) {
  EXPECT_EQ(joined(messageProblems(robot.jsonChannels().at(topic), message)), "")
      << topic << ", " << what << ": " << message.dump();
}

void expectFitsResponse(const RobotOnLoopback& robot, const std::string& service, const json& response,
                        const std::string& what) {
  EXPECT_EQ(joined(messageProblems(robot.services().at(service).response, response)), "")
      << service << ", " << what << ": " << response.dump();
}

TEST(RobotJsonSchemas, EverySchemaTheRobotAdvertisesIsInFoxglovesSubset) {
  for (const char* dir : {"", "/data/robot-session"}) {
    const std::string record_dir = dir;
    SCOPED_TRACE("record_dir \"" + record_dir + "\"");
    RobotOnLoopback robot(SessionManifest{}, record_dir);
    ASSERT_EQ(robot.error(), "");
    // What the robot advertises as JSON: the two channels and both services' requests and responses.
    EXPECT_EQ(robot.jsonChannels().count(topics::kStatus), 1u);
    EXPECT_EQ(robot.jsonChannels().count(topics::kImu), 1u);
    EXPECT_EQ(robot.services().count(topics::kScanNowService), 1u);
    EXPECT_EQ(robot.services().count(topics::kMergeNowService), 1u);
    EXPECT_EQ(robot.schemasChecked(), robot.jsonChannels().size() + 4 * robot.services().size());
    EXPECT_EQ(joined(robot.schemaProblems()), "");
  }
}

TEST(RobotJsonSchemas, TheStatusFitsItsSchemaInEveryStateWithAndWithoutItsOptionalFields) {
  const Session& session = shortSession();
  for (const char* dir : {"", "/data/robot-session"}) {
    const std::string record_dir = dir;
    SCOPED_TRACE("record_dir \"" + record_dir + "\"");
    RobotOnLoopback robot(session.manifest, record_dir);
    ASSERT_EQ(robot.error(), "");
    ASSERT_TRUE(robot.subscribe(topics::kStatus));
    ASSERT_TRUE(robot.subscribe(topics::kImu));
    Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, PipelineSettings{});
    ASSERT_TRUE(pipeline) << pipeline.message();

    // Before any input: no scan, no registration; record_dir only when recording. Absent, not null.
    robot.publisher().publishStatus(*pipeline, "running");
    std::optional<json> status = robot.nextMessage(topics::kStatus);
    ASSERT_TRUE(status);
    expectFits(robot, topics::kStatus, *status, "before any input");
    EXPECT_FALSE(status->contains("newest_scan"));
    EXPECT_FALSE(status->contains("last_registration"));
    EXPECT_EQ(status->contains("record_dir"), !record_dir.empty());
    EXPECT_EQ(status->value("record_dir", std::string()), record_dir);
    ASSERT_EQ(status->at("clients").size(), 1u);  // the raw client: an array of objects to check

    // During the run: after every scan, until a registration has run.
    std::size_t scans = 0;
    for (const sim::SensorEvent& e : sim::arrivalOrder(session)) {
      ASSERT_TRUE(sim::feed(*pipeline, session, e));
      if (pipeline->result().scans.size() == scans) continue;
      scans = pipeline->result().scans.size();
      robot.publisher().publishStatus(*pipeline, "running");
      status = robot.nextMessage(topics::kStatus);
      ASSERT_TRUE(status);
      expectFits(robot, topics::kStatus, *status, "after scan " + std::to_string(scans - 1));
      EXPECT_TRUE(status->contains("newest_scan"));
    }
    ASSERT_GE(scans, 3u);
    EXPECT_TRUE(status->contains("last_registration")) << status->dump();
    ASSERT_TRUE(pipeline->finish());

    // The run's ends.
    for (const char* state : {"finished", "stopped", "failed"}) {
      robot.publisher().publishStatus(*pipeline, state, std::string("the run ") + state);
      status = robot.nextMessage(topics::kStatus);
      ASSERT_TRUE(status);
      expectFits(robot, topics::kStatus, *status, state);
      EXPECT_EQ(status->value("state", ""), state);
    }

    // IMU samples; one with a non-finite value is not sent (every field is required and null is not a number).
    ImuSample bad = session.imu.front();
    bad.rate_B_rad_s.z() = std::numeric_limits<double>::quiet_NaN();
    robot.publisher().publishImu(bad);
    for (std::size_t i = 0; i < 3; ++i) {
      robot.publisher().publishImu(session.imu[i]);
      const std::optional<json> imu = robot.nextMessage(topics::kImu);
      ASSERT_TRUE(imu);
      expectFits(robot, topics::kImu, *imu, "sample " + std::to_string(i));
      EXPECT_EQ(imu->value("t_s", -1.0), session.imu[i].t_s);
    }
  }
}

TEST(RobotJsonSchemas, TheServiceResponsesFitTheirSchemasWithAndWithoutTheirOptionalValues) {
  const Session& session = shortSession();
  RobotOnLoopback robot(session.manifest, "");
  ASSERT_EQ(robot.error(), "");
  // scan_now asks the pipeline for its next scan: a pipeline of its own, so the run below keeps its spacing.
  Result<OnlinePipeline> idle = OnlinePipeline::create(session.manifest, PipelineSettings{});
  Result<OnlinePipeline> pipeline = OnlinePipeline::create(session.manifest, PipelineSettings{});
  ASSERT_TRUE(idle) << idle.message();
  ASSERT_TRUE(pipeline) << pipeline.message();
  std::string failure;

  // scan_now where the source knows its next scan (the simulator): next_scan and eta_s.
  const robot::RobotServices::Context known{*idle, "running", [] { return robot::NextScan{4, 12.5}; }};
  std::optional<json> response = robot.call(topics::kScanNowService, known, failure);
  ASSERT_TRUE(response) << failure;
  expectFitsResponse(robot, topics::kScanNowService, *response, "next scan known");
  EXPECT_EQ(response->value("next_scan", -1), 4);
  EXPECT_EQ(response->value("eta_s", -1.0), 12.5);

  // ... and where it does not (the devices): both left out.
  const robot::RobotServices::Context unknown{*idle, "running", {}};
  response = robot.call(topics::kScanNowService, unknown, failure);
  ASSERT_TRUE(response) << failure;
  expectFitsResponse(robot, topics::kScanNowService, *response, "next scan unknown");
  EXPECT_FALSE(response->contains("next_scan"));
  EXPECT_FALSE(response->contains("eta_s"));

  // merge_now on the run's last scan (skipped by the spacing): the registration runs.
  for (const sim::SensorEvent& e : sim::arrivalOrder(session)) ASSERT_TRUE(sim::feed(*pipeline, session, e));
  ASSERT_TRUE(pipeline->finish());
  ASSERT_FALSE(pipeline->result().scans.back().merged);
  const robot::RobotServices::Context finished{*pipeline, "finished", {}};
  response = robot.call(topics::kMergeNowService, finished, failure);
  ASSERT_TRUE(response) << failure;
  expectFitsResponse(robot, topics::kMergeNowService, *response, "the last scan merged now");
  EXPECT_TRUE(response->contains("rmse_m"));

  // The responses the run above did not produce, from the encoders the services reply with: a rejected
  // registration without inliers (no rmse_m), an accepted one, a next scan without a known time.
  MergeOutcome rejected;
  rejected.scan_index = 7;
  rejected.registration.accepted = false;
  rejected.registration.rejection_reason = "too few inliers";
  response = json::parse(robot::mergeNowResponse(rejected));
  expectFitsResponse(robot, topics::kMergeNowService, *response, "rejected, no inliers");
  EXPECT_FALSE(response->contains("rmse_m"));
  EXPECT_EQ(response->value("reason", ""), "too few inliers");
  MergeOutcome accepted;
  accepted.scan_index = 7;
  accepted.registration.accepted = true;
  accepted.registration.num_inliers = 900;
  accepted.registration.rms_m = 0.012;
  response = json::parse(robot::mergeNowResponse(accepted));
  expectFitsResponse(robot, topics::kMergeNowService, *response, "accepted");
  EXPECT_EQ(response->value("rmse_m", -1.0), 0.012);
  response = json::parse(robot::scanNowResponse(robot::NextScan{2, std::numeric_limits<double>::infinity()}));
  expectFitsResponse(robot, topics::kScanNowService, *response, "next scan at an unknown time");
  EXPECT_FALSE(response->contains("eta_s"));
  EXPECT_EQ(response->value("message", ""), "scan 2, the robot's next stop, will be used whatever the scan spacing");
  response = json::parse(robot::scanNowResponse(std::nullopt));
  expectFitsResponse(robot, topics::kScanNowService, *response, "no next scan");

  // The requests the services take fit their request schemas too.
  for (const char* service : {topics::kScanNowService, topics::kMergeNowService})
    EXPECT_EQ(joined(messageProblems(robot.services().at(service).request, json::object())), "") << service;
}

}  // namespace
}  // namespace tilam::live

// live_probe: our own client (LiveClient + the foxglove decoders) watching a tilam-robot, for
// robot_live_test.sh: it runs beside the npm client, decodes every message of every advertised channel with
// tilam::foxglove, and stops once /tilam/status says the run reached --until-state.
//
//   live_probe --url ws://127.0.0.1:PORT [--token T] --until-state finished --timeout-s S --out summary.json
//              [--status-out status.json]   (the last /tilam/status message as it came)
//   live_probe --url ws://127.0.0.1:PORT [--token T] --call SERVICE [--payload JSON] [--until-state S] --timeout-s S
//              calls SERVICE (once it is advertised, after the state when --until-state is given) and prints
//              {"service": NAME, "ok": bool, "reply": <the response JSON> | "<the failure message>"} on stdout.
//
// Exit 0 when the state was reached (the call answered with a response) and every message decoded; 1 on a
// decoding error; 2 on timeout; 3 when the service answered with a failure.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "tilam/foxglove/messages.h"
#include "tilam/live/live_client.h"

namespace {

using namespace tilam;

struct TopicSummary {
  std::uint64_t count = 0;
  std::uint64_t decode_errors = 0;
  std::string first_error;
  std::uint64_t last_points = 0;  // point clouds
};

// Decodes `payload` as the channel's schema; an empty string when it decodes.
std::string decodeProblem(const live::Channel& channel, std::string_view payload, TopicSummary& summary) {
  const std::string& schema = channel.spec.schema_name;
  if (channel.spec.encoding == "json") {
    return nlohmann::json::accept(payload) ? "" : "not JSON";
  }
  if (schema == "foxglove.PoseInFrame") {
    auto r = foxglove::decodePoseInFrame(payload);
    return r ? "" : r.message();
  }
  if (schema == "foxglove.PosesInFrame") {
    auto r = foxglove::decodePosesInFrame(payload);
    return r ? "" : r.message();
  }
  if (schema == "foxglove.FrameTransform") {
    auto r = foxglove::decodeFrameTransform(payload);
    return r ? "" : r.message();
  }
  if (schema == "foxglove.PointCloud") {
    auto r = foxglove::decodePointCloud(payload);
    if (r) summary.last_points = r->cloud.size();
    return r ? "" : r.message();
  }
  if (schema == "foxglove.SceneUpdate") {
    auto r = foxglove::decodeSceneUpdate(payload);
    return r ? "" : r.message();
  }
  return "unknown schema " + schema;
}

}  // namespace

int main(int argc, char** argv) {
  std::string url, token, until_state = "finished", out, status_out, call, payload = "{}";
  bool until_given = false;
  double timeout_s = 60.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--url")
      url = value;
    else if (key == "--token")
      token = value;
    else if (key == "--until-state") {
      until_state = value;
      until_given = true;
    } else if (key == "--call")
      call = value;
    else if (key == "--payload")
      payload = value;
    else if (key == "--timeout-s")
      timeout_s = std::stod(value);
    else if (key == "--out")
      out = value;
    else if (key == "--status-out")
      status_out = value;
    else {
      std::cerr << "live_probe: unknown option " << key << "\n";
      return 1;
    }
  }
  const std::string prefix = "ws://";
  const std::size_t colon = url.rfind(':');
  if (url.rfind(prefix, 0) != 0 || colon == std::string::npos || colon < prefix.size()) {
    std::cerr << "live_probe: --url ws://HOST:PORT expected, got '" << url << "'\n";
    return 1;
  }
  live::LiveClientSettings settings;
  settings.host = url.substr(prefix.size(), colon - prefix.size());
  settings.port = static_cast<std::uint16_t>(std::stoi(url.substr(colon + 1)));
  settings.token = token;

  std::mutex mutex;
  std::map<std::string, TopicSummary> topics;
  std::atomic<bool> reached{false};
  std::string last_state, last_status;
  live::LiveClient::Callbacks callbacks;
  callbacks.on_message = [&](const live::Channel& channel, std::uint64_t, std::string_view payload) {
    std::lock_guard<std::mutex> lock(mutex);
    TopicSummary& t = topics[channel.spec.topic];
    ++t.count;
    const std::string problem = decodeProblem(channel, payload, t);
    if (!problem.empty() && t.decode_errors++ == 0) t.first_error = problem;
    if (channel.spec.topic == "/tilam/status" && problem.empty()) {
      last_status = std::string(payload);
      last_state = nlohmann::json::parse(payload).value("state", "");
      if (last_state == until_state) reached = true;
    }
  };
  Result<std::unique_ptr<live::LiveClient>> client = live::LiveClient::start(settings, callbacks);
  if (!client) {
    std::cerr << "live_probe: " << client.message() << "\n";
    return 1;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  if (!call.empty() && !until_given) reached = true;
  while (!reached && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  // The call, retried while the client is not connected or the service not yet advertised.
  std::optional<Result<std::string>> reply;
  while (!call.empty() && reached && std::chrono::steady_clock::now() < deadline) {
    std::mutex call_mutex;
    std::condition_variable answered;
    std::optional<Result<std::string>> r;
    (*client)->callService(call, payload, [&](Result<std::string> result) {
      std::lock_guard<std::mutex> lock(call_mutex);
      r = std::move(result);
      answered.notify_all();
    });
    std::unique_lock<std::mutex> lock(call_mutex);
    answered.wait(lock, [&] { return r.has_value(); });  // the client's service timeout bounds this
    const bool not_yet = !*r && (r->message().find("not connected") != std::string::npos ||
                                 r->message().find("not advertised") != std::string::npos);
    if (!not_yet) {
      reply = std::move(r);
      break;
    }
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const live::LiveClientStats stats = (*client)->stats();
  (*client)->stop();

  nlohmann::json summary = {{"reached", reached.load()}, {"state", last_state}, {"reconnects", stats.reconnects}};
  bool decode_errors = false;
  for (const auto& [topic, t] : topics) {
    summary["topics"][topic] = {{"count", t.count},
                                {"decode_errors", t.decode_errors},
                                {"first_error", t.first_error},
                                {"last_points", t.last_points}};
    decode_errors = decode_errors || t.decode_errors > 0;
  }
  if (!out.empty()) std::ofstream(out) << summary.dump(2) << "\n";
  if (!status_out.empty()) {
    std::lock_guard<std::mutex> lock(mutex);
    std::ofstream(status_out) << last_status << "\n";
  }
  if (decode_errors) {
    std::cerr << "live_probe: messages that do not decode: " << summary.dump() << "\n";
    return 1;
  }
  if (!reached) {
    std::cerr << "live_probe: /tilam/status never reached '" << until_state << "' within " << timeout_s << " s\n";
    return 2;
  }
  if (!call.empty()) {
    if (!reply) {
      std::cerr << "live_probe: " << call << " not answered within " << timeout_s << " s\n";
      return 2;
    }
    nlohmann::json printed = {{"service", call}, {"ok", reply->isOk()}};
    if (*reply) {
      const nlohmann::json response = nlohmann::json::parse(reply->value(), nullptr, false);
      printed["reply"] = response.is_discarded() ? nlohmann::json(reply->value()) : response;
    } else {
      printed["reply"] = reply->message();
    }
    std::cout << printed.dump() << "\n";
    return *reply ? 0 : 3;
  }
  std::cout << "live_probe: " << topics.size() << " topics decoded, state " << last_state << "\n";
  return 0;
}

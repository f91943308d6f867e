// LiveServer and LiveClient over loopback (127.0.0.1, ephemeral ports): delivery, latching, services, access,
// malformed clients and slow clients. Every wait has a deadline that fails the test; nothing depends on timing
// beyond that.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "raw_websocket.h"
#include "tilam/live/live_client.h"
#include "tilam/live/live_server.h"

namespace tilam::live {
namespace {

using test::RawWebSocket;
using namespace std::chrono_literals;

constexpr auto kDeadline = 10s;

bool waitUntil(const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() + kDeadline;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(2ms);
  }
  return true;
}

std::string randomPayload(std::mt19937& rng, std::size_t n) {
  std::string s(n, '\0');
  for (char& c : s) c = char(rng() & 0xFF);
  return s;
}

ChannelSpec jsonChannel(const std::string& topic) { return {topic, "json", "tilam.Test", "jsonschema", "{}"}; }

// Loopback on an ephemeral port.
LiveServerSettings testSettings() {
  LiveServerSettings settings;
  settings.port = 0;
  return settings;
}

std::unique_ptr<LiveServer> startServer(const LiveServerSettings& settings = testSettings(),
                                        LiveServer::EventCallback events = {}) {
  auto server = LiveServer::start(settings, std::move(events));
  EXPECT_TRUE(server) << (server ? "" : server.message());
  return server ? std::move(server).value() : nullptr;
}

// A LiveClient that records what it receives.
struct Received {
  std::string topic;
  std::uint64_t log_time_ns;
  std::string payload;
};

class RecordingClient {
 public:
  explicit RecordingClient(std::uint16_t port, std::vector<std::string> topics = {}, std::string token = "") {
    LiveClientSettings settings;
    settings.port = port;
    settings.topics = std::move(topics);
    settings.token = std::move(token);
    settings.reconnect_initial_s = 0.02;
    settings.reconnect_max_s = 0.2;
    LiveClient::Callbacks callbacks;
    callbacks.on_message = [this](const Channel& channel, std::uint64_t t, std::string_view payload) {
      std::lock_guard<std::mutex> lock(mutex_);
      received_.push_back({channel.spec.topic, t, std::string(payload)});
    };
    callbacks.on_link_state = [this](LinkState state, const std::string& message) {
      std::lock_guard<std::mutex> lock(mutex_);
      link_messages_.push_back(message);
      if (state == LinkState::Connected) ++connects_;
    };
    callbacks.on_status = [this](const StatusMessage& status) {
      std::lock_guard<std::mutex> lock(mutex_);
      statuses_.push_back(status.message);
    };
    auto client = LiveClient::start(settings, callbacks);
    EXPECT_TRUE(client) << (client ? "" : client.message());
    if (client) client_ = std::move(client).value();
  }
  ~RecordingClient() {
    if (client_) client_->stop();
  }

  LiveClient& client() { return *client_; }
  std::vector<Received> received() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  std::size_t count() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_.size();
  }
  bool hasPayload(const std::string& payload) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& r : received_) {
      if (r.payload == payload) return true;
    }
    return false;
  }
  int connects() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return connects_;
  }
  std::vector<std::string> linkMessages() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return link_messages_;
  }
  std::vector<std::string> statuses() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return statuses_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Received> received_;
  std::vector<std::string> link_messages_;
  std::vector<std::string> statuses_;
  int connects_ = 0;
  std::unique_ptr<LiveClient> client_;
};

std::size_t totalSubscriptions(const LiveServer& server) {
  std::size_t n = 0;
  for (const auto& c : server.stats().clients) n += c.subscriptions;
  return n;
}

// Waits for a service call's result.
Result<std::string> callAndWait(LiveClient& client, const std::string& name, const std::string& payload) {
  std::mutex m;
  std::condition_variable cv;
  std::optional<Result<std::string>> result;
  client.callService(name, payload, [&](Result<std::string> r) {
    std::lock_guard<std::mutex> lock(m);
    result = std::move(r);
    cv.notify_all();
  });
  std::unique_lock<std::mutex> lock(m);
  if (!cv.wait_for(lock, kDeadline, [&] { return result.has_value(); })) return Error("timed out");
  return *result;
}

TEST(LiveServer, ClientReceivesExactPayloadsOfItsTopicsOnly) {
  auto server = startServer();
  ASSERT_TRUE(server);
  const ChannelId a = server->addChannel(jsonChannel("/a"), {false, 64});
  const ChannelId b = server->addChannel(jsonChannel("/b"), {false, 64});
  RecordingClient client(server->port(), {"/a"});
  ASSERT_TRUE(waitUntil([&] { return totalSubscriptions(*server) == 1; }));
  std::mt19937 rng(3);
  std::vector<std::string> sent;
  for (int i = 0; i < 50; ++i) {
    sent.push_back(randomPayload(rng, 1 + rng() % 5000));
    server->publish(a, 1000 + i, sent.back());
    server->publish(b, 1000 + i, "not subscribed");
  }
  ASSERT_TRUE(waitUntil([&] { return client.count() == sent.size(); }));
  const auto received = client.received();
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(received[i].topic, "/a");
    EXPECT_EQ(received[i].log_time_ns, 1000 + i);
    EXPECT_EQ(received[i].payload, sent[i]) << i;
  }
  const auto stats = client.client().stats();
  EXPECT_EQ(stats.state, LinkState::Connected);
  EXPECT_EQ(stats.topics.at("/a").messages, sent.size());
  std::uint64_t bytes = 0;
  for (const auto& p : sent) bytes += p.size();
  EXPECT_EQ(stats.topics.at("/a").bytes, bytes);
  EXPECT_GT(stats.topics.at("/a").rate_hz, 0.0);  // all received within the rate window
  EXPECT_EQ(stats.topics.count("/b"), 0u);
  EXPECT_EQ(server->stats().clients.at(0).messages_dropped, 0u);
}

TEST(LiveServer, ChannelAddedLaterIsAdvertisedAndSubscribed) {
  auto server = startServer();
  ASSERT_TRUE(server);
  RecordingClient client(server->port());
  ASSERT_TRUE(waitUntil([&] { return server->stats().clients.size() == 1; }));
  const ChannelId late = server->addChannel(jsonChannel("/late"));
  ASSERT_TRUE(waitUntil([&] { return totalSubscriptions(*server) == 1; }));
  server->publish(late, 5, "hello");
  EXPECT_TRUE(waitUntil([&] { return client.hasPayload("hello"); }));
}

TEST(LiveServer, LatchedMessageReachesALateSubscriberAtOnce) {
  auto server = startServer();
  ASSERT_TRUE(server);
  const ChannelId map = server->addChannel(jsonChannel("/map"), {true, 1});
  server->publish(map, 1, "old map");
  server->publish(map, 2, "current map");
  ASSERT_TRUE(waitUntil([&] { return server->stats().messages_published == 2; }));
  RecordingClient client(server->port());
  ASSERT_TRUE(waitUntil([&] { return client.count() == 1; }));
  EXPECT_EQ(client.received().at(0).payload, "current map");
  EXPECT_EQ(client.received().at(0).log_time_ns, 2u);
}

TEST(LiveServer, LatchedMessageIsResentOnEachOfTwentyReconnects) {
  auto server = startServer();
  ASSERT_TRUE(server);
  const std::uint16_t port = server->port();
  server->publish(server->addChannel(jsonChannel("/map"), {true, 1}), 0, "map 0");
  RecordingClient client(port);
  ASSERT_TRUE(waitUntil([&] { return client.hasPayload("map 0"); }));
  for (int i = 1; i <= 20; ++i) {
    server->stop();
    server.reset();
    LiveServerSettings settings = testSettings();
    settings.port = port;
    server = startServer(settings);
    ASSERT_TRUE(server) << "restart " << i;
    server->publish(server->addChannel(jsonChannel("/map"), {true, 1}), i, "map " + std::to_string(i));
    ASSERT_TRUE(waitUntil([&] { return client.hasPayload("map " + std::to_string(i)); })) << "reconnect " << i;
  }
  EXPECT_EQ(client.connects(), 21);
  EXPECT_EQ(client.client().stats().reconnects, 20u);
}

TEST(LiveServer, ServiceCallsReturnTheReplyOrTheFailure) {
  auto server = startServer();
  ASSERT_TRUE(server);
  const ServiceSpec echo{
      "/echo", "tilam.Echo", {"json", "Req", "jsonschema", "{}"}, {"json", "Res", "jsonschema", "{}"}};
  server->addService(echo,
                     [](std::string_view request) { return ServiceReply::success("echo:" + std::string(request)); });
  ServiceSpec refuse = echo;
  refuse.name = "/refuse";
  server->addService(refuse, [](std::string_view) { return ServiceReply::failure("not in this mode"); });
  RecordingClient client(server->port());
  ASSERT_TRUE(waitUntil([&] { return client.connects() == 1; }));
  Result<std::string> ok = Error("not called");
  ASSERT_TRUE(waitUntil([&] {
    ok = callAndWait(client.client(), "/echo", R"({"x":1})");
    return ok.isOk();
  })) << ok.message();  // until the advertiseServices has arrived
  EXPECT_EQ(*ok, R"(echo:{"x":1})");
  const auto failed = callAndWait(client.client(), "/refuse", "{}");
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.message(), "not in this mode");
  const auto unknown = callAndWait(client.client(), "/nope", "{}");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.message(), "service '/nope': not advertised by the server");
}

// Responders an asynchronous service handed out, for the test to answer later from its own thread.
class HeldCalls {
 public:
  void hold(std::string_view request, LiveServer::ServiceResponder reply) {
    std::lock_guard<std::mutex> lock(mutex_);
    calls_.push_back({std::string(request), std::move(reply)});
  }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_.size();
  }
  std::pair<std::string, LiveServer::ServiceResponder> at(std::size_t i) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return calls_.at(i);
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, LiveServer::ServiceResponder>> calls_;
};

const ServiceSpec kHeldSpec{
    "/held", "tilam.Held", {"json", "Req", "jsonschema", "{}"}, {"json", "Res", "jsonschema", "{}"}};

// A call's result, filled on the client thread.
struct Outcome {
  std::mutex mutex;
  std::vector<Result<std::string>> results;
  void add(Result<std::string> r) {
    std::lock_guard<std::mutex> lock(mutex);
    results.push_back(std::move(r));
  }
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return results.size();
  }
};

// Waits until `client` is connected and `name` advertised to it: the service answers "probe" at once.
void waitForService(LiveClient& client, const std::string& name) {
  ASSERT_TRUE(waitUntil([&] { return callAndWait(client, name, "probe").isOk(); }));
}

TEST(LiveServer, AsyncServiceRepliesFromAnotherThreadWithTwoCallsInFlight) {
  auto server = startServer();
  ASSERT_TRUE(server);
  HeldCalls held;
  server->addAsyncService(kHeldSpec, [&](std::string_view request, LiveServer::ServiceResponder reply) {
    if (request == "probe") return reply(ServiceReply::success("ready"));
    held.hold(request, std::move(reply));
  });
  RecordingClient client(server->port());
  waitForService(client.client(), "/held");
  Outcome a, b;
  client.client().callService("/held", "a", [&](Result<std::string> r) { a.add(std::move(r)); });
  client.client().callService("/held", "b", [&](Result<std::string> r) { b.add(std::move(r)); });
  ASSERT_TRUE(waitUntil([&] { return held.size() == 2; }));
  EXPECT_EQ(a.size() + b.size(), 0u);  // both in flight
  // The second call answered first, each from another thread; a second reply to a call is ignored.
  std::thread replier([&] {
    for (std::size_t i : {1, 0}) {
      const auto [request, reply] = held.at(i);
      if (request == "a")
        reply(ServiceReply::failure("a refused"));
      else
        reply(ServiceReply::success("reply to " + request));
      reply(ServiceReply::success("twice"));
    }
  });
  replier.join();
  ASSERT_TRUE(waitUntil([&] { return a.size() == 1 && b.size() == 1; }));
  ASSERT_FALSE(a.results[0]);
  EXPECT_EQ(a.results[0].message(), "a refused");
  ASSERT_TRUE(b.results[0]) << b.results[0].message();
  EXPECT_EQ(*b.results[0], "reply to b");
  // The connection goes on: a further call, answered at once.
  const Result<std::string> after = callAndWait(client.client(), "/held", "probe");
  ASSERT_TRUE(after) << after.message();
  EXPECT_EQ(*after, "ready");
  EXPECT_EQ(a.size() + b.size(), 2u);
  EXPECT_EQ(server->stats().protocol_errors, 0u);
}

TEST(LiveServer, AsyncReplyAfterTheClientLeftOrTheServerStoppedIsDropped) {
  auto server = startServer();
  ASSERT_TRUE(server);
  HeldCalls held;
  server->addAsyncService(kHeldSpec, [&](std::string_view request, LiveServer::ServiceResponder reply) {
    if (request == "probe") return reply(ServiceReply::success("ready"));
    held.hold(request, std::move(reply));
  });
  {
    RecordingClient gone(server->port());
    waitForService(gone.client(), "/held");
    Outcome lost;
    gone.client().callService("/held", "x", [&](Result<std::string> r) { lost.add(std::move(r)); });
    ASSERT_TRUE(waitUntil([&] { return held.size() == 1; }));
    gone.client().stop();
    ASSERT_EQ(lost.size(), 1u);  // the client fails its own pending call when it leaves
    EXPECT_FALSE(lost.results[0]);
  }
  ASSERT_TRUE(waitUntil([&] { return server->stats().clients.empty(); }));
  std::thread([&] { held.at(0).second(ServiceReply::success("too late")); }).join();
  // The server serves the next client as before.
  RecordingClient next(server->port());
  waitForService(next.client(), "/held");
  Outcome pending;
  next.client().callService("/held", "y", [&](Result<std::string> r) { pending.add(std::move(r)); });
  ASSERT_TRUE(waitUntil([&] { return held.size() == 2; }));
  EXPECT_EQ(server->stats().protocol_errors, 0u);
  // A reply after stop() goes nowhere, and the client learns that the link is gone.
  server->stop();
  held.at(1).second(ServiceReply::success("after stop"));
  ASSERT_TRUE(waitUntil([&] { return pending.size() == 1; }));
  EXPECT_FALSE(pending.results[0]);
}

TEST(LiveClient, ServiceCallWithoutAReplyTimesOutAndTheLateReplyIsIgnored) {
  auto server = startServer();
  ASSERT_TRUE(server);
  HeldCalls held;
  server->addAsyncService(kHeldSpec, [&](std::string_view request, LiveServer::ServiceResponder reply) {
    if (request == "probe") return reply(ServiceReply::success("ready"));
    held.hold(request, std::move(reply));
  });
  LiveClientSettings settings;
  settings.port = server->port();
  settings.service_timeout_s = 0.25;
  auto client = LiveClient::start(settings, {});
  ASSERT_TRUE(client) << client.message();
  waitForService(**client, "/held");
  Outcome never;
  (*client)->callService("/held", "never", [&](Result<std::string> r) { never.add(std::move(r)); });
  ASSERT_TRUE(waitUntil([&] { return never.size() == 1; }));
  ASSERT_FALSE(never.results[0]);
  EXPECT_EQ(never.results[0].message(), "service /held: no reply within 0.25 s");
  ASSERT_EQ(held.size(), 1u);
  held.at(0).second(ServiceReply::success("late"));
  // Replies arrive in order: once the next call's reply is in, the late one has been seen and ignored.
  const Result<std::string> next = callAndWait(**client, "/held", "probe");
  ASSERT_TRUE(next) << next.message();
  EXPECT_EQ(never.size(), 1u);
  (*client)->stop();
}

TEST(LiveServer, ServiceCallForAnUnknownIdFailsWithoutClosing) {
  auto server = startServer();
  ASSERT_TRUE(server);
  auto raw = RawWebSocket::connect(server->port(), {});
  ASSERT_TRUE(raw);
  ASSERT_EQ(raw->httpStatus(), 101);
  ASSERT_TRUE(raw->send(2, encodeCallService({42, 7, "json", "{}"})));
  for (;;) {
    const auto frame = raw->read();
    ASSERT_TRUE(frame);
    if (frame->opcode != 1 || nlohmann::json::parse(frame->payload)["op"] != "serviceCallFailure") continue;
    const auto failure = decodeServerText(frame->payload);
    ASSERT_TRUE(failure);
    EXPECT_EQ(std::get<ServiceCallFailure>(*failure).message, "unknown service id 42");
    EXPECT_EQ(std::get<ServiceCallFailure>(*failure).call_id, 7u);
    break;
  }
  EXPECT_EQ(server->stats().clients.size(), 1u);
}

TEST(LiveServer, WrongOrMissingTokenIsRefusedWith401) {
  LiveServerSettings settings = testSettings();
  settings.token = "s3cret-token";
  std::mutex m;
  std::vector<std::string> events;
  auto server = startServer(settings, [&](const LiveServerEvent& e) {
    std::lock_guard<std::mutex> lock(m);
    events.push_back(e.message);
  });
  ASSERT_TRUE(server);
  RawWebSocket::Options none;
  RawWebSocket::Options wrong;
  wrong.extra_headers = "Authorization: Bearer guess\r\n";
  RawWebSocket::Options wrong_query;
  wrong_query.resource = "/?token=s3cret";
  for (const auto& options : {none, wrong, wrong_query}) {
    auto raw = RawWebSocket::connect(server->port(), options);
    ASSERT_TRUE(raw);
    EXPECT_EQ(raw->httpStatus(), 401) << options.extra_headers << options.resource;
  }
  EXPECT_EQ(server->stats().refused_connections, 3u);
  EXPECT_TRUE(server->stats().clients.empty());

  RecordingClient client(server->port(), {}, "wrong");
  ASSERT_TRUE(waitUntil([&] {
    for (const auto& message : client.linkMessages()) {
      if (message == "connection failed: HTTP 401") return true;
    }
    return false;
  }));
  std::lock_guard<std::mutex> lock(m);
  for (const auto& e : events) EXPECT_EQ(e.find("s3cret"), std::string::npos) << e;
}

TEST(LiveServer, RightTokenInHeaderOrQueryIsAccepted) {
  LiveServerSettings settings = testSettings();
  settings.token = "s3cret-token";
  auto server = startServer(settings);
  ASSERT_TRUE(server);
  RawWebSocket::Options header;
  header.extra_headers = "Authorization: Bearer s3cret-token\r\n";
  RawWebSocket::Options query;
  query.resource = "/?client=viewer&token=s3cret%2Dtoken";
  for (const auto& options : {header, query}) {
    auto raw = RawWebSocket::connect(server->port(), options);
    ASSERT_TRUE(raw);
    EXPECT_EQ(raw->httpStatus(), 101);
    EXPECT_NE(raw->responseHeaders().find("foxglove.websocket.v1"), std::string::npos);
  }
  RecordingClient client(server->port(), {}, "s3cret-token");
  EXPECT_TRUE(waitUntil([&] { return client.connects() == 1; }));
}

TEST(LiveServer, HandshakeWithoutTheSubprotocolIsRefused) {
  auto server = startServer();
  ASSERT_TRUE(server);
  RawWebSocket::Options options;
  options.offer_subprotocol = false;
  auto raw = RawWebSocket::connect(server->port(), options);
  ASSERT_TRUE(raw);
  EXPECT_EQ(raw->httpStatus(), 400);
  EXPECT_EQ(server->stats().refused_connections, 1u);
}

TEST(LiveServerSettings, NonLoopbackHostNeedsAToken) {
  LiveServerSettings settings;
  settings.host = "0.0.0.0";
  EXPECT_EQ(settings.validate().message(), "--token is required to listen on 0.0.0.0:8765 (not a loopback address)");
  EXPECT_EQ(LiveServer::start(settings).message(), settings.validate().message());
  settings.token = "t";
  EXPECT_TRUE(settings.validate());
  for (const char* loopback : {"127.0.0.1", "127.1.2.3", "::1", "localhost"}) {
    LiveServerSettings local;
    local.host = loopback;
    EXPECT_TRUE(local.validate()) << loopback;
  }
  LiveServerSettings bad;
  bad.pump_interval_ms = 0;
  EXPECT_EQ(bad.validate().message(), "pump_interval_ms: 0 is outside 1..1000");
}

TEST(LiveServer, BindErrorNamesTheAddress) {
  auto first = startServer();
  ASSERT_TRUE(first);
  LiveServerSettings settings = testSettings();
  settings.port = first->port();
  const auto second = LiveServer::start(settings);
  ASSERT_FALSE(second);
  const std::string prefix = "127.0.0.1:" + std::to_string(first->port()) + ": cannot listen: ";
  EXPECT_EQ(second.message().rfind(prefix, 0), 0u) << second.message();
}

// The malformed inputs of a client; each must get a status error naming the problem and a 1002 close, while a
// second client keeps receiving.
struct Malformed {
  int opcode;
  std::string bytes;
  std::string status;
};

TEST(LiveServer, MalformedMessageClosesOnlyThatConnection) {
  std::vector<Malformed> cases = {
      {1, "{not json", "invalid JSON at byte 2 of 9"},
      {1, R"({"op":"dance"})", "unknown op 'dance'"},
      {2, "\x7f\x01", "unknown binary opcode 0x7f"},
      {2, "", "empty binary message (expected an opcode byte)"},
      {1, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})",
       "subscribe: subscriptions[0].channelId: unknown channel 99"},
      {1, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":"1"}]})",
       "subscribe: subscriptions[0].channelId: expected an unsigned 32-bit integer, found string"}};
  auto server = startServer();
  ASSERT_TRUE(server);
  const ChannelId pose = server->addChannel(jsonChannel("/pose"), {false, 16});
  RecordingClient healthy(server->port());
  ASSERT_TRUE(waitUntil([&] { return totalSubscriptions(*server) == 1; }));
  for (std::size_t i = 0; i < cases.size(); ++i) {
    auto raw = RawWebSocket::connect(server->port(), {});
    ASSERT_TRUE(raw);
    ASSERT_EQ(raw->httpStatus(), 101);
    ASSERT_TRUE(raw->send(cases[i].opcode, cases[i].bytes));
    std::optional<std::string> status;
    int close_code = -1;
    while (auto frame = raw->read()) {
      if (frame->opcode == 8) {
        close_code = frame->closeCode();
        break;
      }
      if (frame->opcode != 1) continue;
      const auto message = decodeServerText(frame->payload);
      ASSERT_TRUE(message);
      if (const auto* s = std::get_if<StatusMessage>(&*message)) {
        EXPECT_EQ(s->level, StatusLevel::Error);
        status = s->message;
      }
    }
    EXPECT_EQ(status.value_or("no status"), cases[i].status) << i;
    EXPECT_EQ(close_code, 1002) << i;
    server->publish(pose, i, "still here " + std::to_string(i));
    EXPECT_TRUE(waitUntil([&] { return healthy.hasPayload("still here " + std::to_string(i)); })) << i;
  }
  EXPECT_EQ(server->stats().protocol_errors, cases.size());
  EXPECT_EQ(healthy.client().stats().state, LinkState::Connected);
}

TEST(LiveServer, OversizedMessageClosesWith1009) {
  LiveServerSettings settings = testSettings();
  settings.max_client_message_bytes = 4096;
  auto server = startServer(settings);
  ASSERT_TRUE(server);
  const ChannelId pose = server->addChannel(jsonChannel("/pose"));
  RecordingClient healthy(server->port());
  ASSERT_TRUE(waitUntil([&] { return totalSubscriptions(*server) == 1; }));
  auto raw = RawWebSocket::connect(server->port(), {});
  ASSERT_TRUE(raw);
  ASSERT_EQ(raw->httpStatus(), 101);
  ASSERT_TRUE(raw->send(1, std::string(5000, ' ')));
  EXPECT_EQ(raw->readUntilClose(), 1009);
  ASSERT_TRUE(waitUntil([&] { return server->stats().protocol_errors == 1; }));
  server->publish(pose, 1, "after");
  EXPECT_TRUE(waitUntil([&] { return healthy.hasPayload("after"); }));
}

// Oracle: the server's own count of what it published. While one client never reads, the others receive every
// frame published in the same interval (a burst that cannot fill their buffers, so none of it may be dropped for
// them), in order; the stalled one, its buffer over the limit, is sent none of them and loses all but the newest.
TEST(LiveServer, SlowClientLosesStaleFramesWhileOthersKeepTheirRate) {
  LiveServerSettings settings = testSettings();
  settings.max_buffered_bytes_per_client = 512 * 1024;
  auto server = startServer(settings);
  ASSERT_TRUE(server);
  const ChannelId scan = server->addChannel(jsonChannel("/scan"), {false, 1});
  RecordingClient healthy(server->port());
  RecordingClient other(server->port());
  RawWebSocket::Options stall;
  stall.receive_buffer_bytes = 4096;
  auto stalled = RawWebSocket::connect(server->port(), stall);
  ASSERT_TRUE(stalled);
  ASSERT_EQ(stalled->httpStatus(), 101);
  ASSERT_TRUE(stalled->send(1, encodeSubscribe({{0, scan}})));  // and never reads again
  ASSERT_TRUE(waitUntil([&] { return totalSubscriptions(*server) == 3; }));

  constexpr std::size_t kPayloadBytes = 256 * 1024;
  std::mt19937 rng(11);
  const std::string payload = randomPayload(rng, kPayloadBytes);
  // Fills the stalled client's buffer past the limit, paced by the healthy clients (so they drop none).
  constexpr int kPaced = 200;
  for (int i = 0; i < kPaced; ++i) {
    server->publish(scan, i, payload);
    ASSERT_TRUE(waitUntil([&] { return healthy.count() == std::size_t(i) + 1 && other.count() == std::size_t(i) + 1; }))
        << i;
  }
  const std::string stalled_address = stalled->localAddress();
  const auto before = server->stats();
  for (const auto& c : before.clients) {
    if (c.address == stalled_address) {
      EXPECT_GT(c.messages_dropped, 0u);
    } else {
      EXPECT_EQ(c.messages_dropped, 0u) << "a healthy client";
      EXPECT_EQ(c.messages_sent, std::uint64_t(kPaced));
    }
  }

  // The measured interval: a burst as fast as publish returns. 1000 frames of ~20 bytes cannot fill a healthy
  // client's 512 KiB however late it reads, so each must get all of them.
  constexpr int kBurst = 1000;
  for (int i = 0; i < kBurst; ++i) server->publish(scan, kPaced + i, "burst " + std::to_string(i));
  ASSERT_TRUE(waitUntil([&] { return server->stats().messages_published == std::uint64_t(kPaced + kBurst); }));
  const std::string last = "burst " + std::to_string(kBurst - 1);
  ASSERT_TRUE(waitUntil([&] { return healthy.hasPayload(last) && other.hasPayload(last); }));
  const auto after = server->stats();
  const std::uint64_t published = after.messages_published - before.messages_published;
  EXPECT_EQ(published, std::uint64_t(kBurst));
  for (RecordingClient* client : {&healthy, &other}) {
    const auto received = client->received();
    ASSERT_EQ(received.size(), std::size_t(kPaced) + published) << "every frame published in the burst";
    for (int i = 0; i < kBurst; ++i)
      ASSERT_EQ(received[std::size_t(kPaced + i)].payload, "burst " + std::to_string(i)) << "in order, none twice";
  }
  ASSERT_EQ(after.clients.size(), 3u);
  bool seen_stalled = false;
  const auto find = [&](const LiveServerStats& stats, const std::string& address) {
    for (const auto& c : stats.clients)
      if (c.address == address) return c;
    ADD_FAILURE() << "no client " << address;
    return stats.clients.front();
  };
  for (const auto& c : after.clients) {
    const auto& b = find(before, c.address);
    if (c.address == stalled_address) {
      seen_stalled = true;
      // Sent none of the burst; every frame but the newest (still queued) dropped, and the one queued before.
      EXPECT_EQ(c.messages_sent, b.messages_sent);
      EXPECT_GE(c.messages_dropped - b.messages_dropped, published - 1);
      EXPECT_LE(c.messages_dropped - b.messages_dropped, published);
      // below the limit before each send, so at most one frame over it
      EXPECT_LE(c.max_buffered_bytes, settings.max_buffered_bytes_per_client + kPayloadBytes + 13);
    } else {
      EXPECT_EQ(c.messages_sent - b.messages_sent, published) << "a healthy client's rate: all that was published";
      EXPECT_EQ(c.messages_dropped, 0u);
    }
  }
  EXPECT_TRUE(seen_stalled) << stalled_address;
  EXPECT_EQ(healthy.client().stats().topics.at("/scan").messages, healthy.count());
}

TEST(LiveServer, StopClosesClientsWithGoingAway) {
  auto server = startServer();
  ASSERT_TRUE(server);
  auto raw = RawWebSocket::connect(server->port(), {});
  ASSERT_TRUE(raw);
  ASSERT_EQ(raw->httpStatus(), 101);
  ASSERT_TRUE(waitUntil([&] { return server->stats().clients.size() == 1; }));
  std::thread stopper([&] { server->stop(); });
  EXPECT_EQ(raw->readUntilClose(), 1001);
  stopper.join();
  server->stop();  // idempotent
}

TEST(LiveClient, KeepsRetryingWhileNoServerListensAndCallsFailAtOnce) {
  std::uint16_t port = 0;
  {
    auto gone = startServer();
    ASSERT_TRUE(gone);
    port = gone->port();
  }
  RecordingClient client(port);
  ASSERT_TRUE(waitUntil([&] {
    int failures = 0;
    for (const auto& message : client.linkMessages()) failures += message.rfind("connection failed: ", 0) == 0;
    return failures >= 3;
  }));
  EXPECT_NE(client.client().stats().state, LinkState::Connected);
  const auto call = callAndWait(client.client(), "/echo", "{}");
  ASSERT_FALSE(call);
  EXPECT_EQ(call.message(), "service '/echo': not connected");
}

TEST(LiveClientSettings, ValidateNamesTheBadField) {
  LiveClientSettings settings;
  settings.reconnect_max_s = 0.1;
  EXPECT_EQ(settings.validate().message(), "reconnect_max_s: must be >= reconnect_initial_s");
  settings = {};
  settings.service_timeout_s = 0.0;
  EXPECT_EQ(settings.validate().message(), "service_timeout_s: must be in (0, 86400]");
  settings = {};
  settings.port = 0;
  EXPECT_EQ(LiveClient::start(settings, {}).message(), "port: 0 is not a port to connect to");
}

TEST(LiveServer, BroadcastStatusReachesClients) {
  auto server = startServer();
  ASSERT_TRUE(server);
  RecordingClient client(server->port());
  ASSERT_TRUE(waitUntil([&] { return server->stats().clients.size() == 1; }));
  server->broadcastStatus(StatusLevel::Warning, "battery low");
  EXPECT_TRUE(waitUntil([&] {
    for (const auto& s : client.statuses()) {
      if (s == "battery low") return true;
    }
    return false;
  }));
}

}  // namespace
}  // namespace tilam::live

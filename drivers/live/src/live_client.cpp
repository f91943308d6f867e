// LiveClient on websocketpp 0.8 over standalone asio: one io thread runs the connection, the reconnect timer and
// the work handed over by callService() and stop().
#include "tilam/live/live_client.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>

#include <websocketpp/client.hpp>
#include <websocketpp/config/asio_no_tls_client.hpp>

namespace tilam::live {
namespace {

using WsClient = websocketpp::client<websocketpp::config::asio_client>;
using Hdl = websocketpp::connection_hdl;
using SteadyClock = std::chrono::steady_clock;

// How long stop() waits for the close handshake before it drops the connection.
constexpr auto kStopGrace = std::chrono::milliseconds(500);

struct TopicCounters {
  LiveTopicStats stats;
  std::deque<SteadyClock::time_point> recent;  // receive times within the rate window
};

// "10", "0.25": the shortest text that gives the value back to 6 digits.
std::string formatSeconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", s);
  return text;
}

}  // namespace

struct LiveClient::Impl {
  LiveClientSettings settings;
  Callbacks callbacks;
  WsClient client;
  std::thread thread;
  std::atomic<bool> stopped{false};

  // Server thread state.
  WsClient::connection_ptr connection;
  WsClient::timer_ptr reconnect_timer;
  WsClient::timer_ptr stop_timer;
  double backoff_s = 0.0;
  bool opened_once = false;
  bool open = false;
  bool stopping = false;
  std::map<ChannelId, Channel> channels;
  std::map<std::uint32_t, ChannelId> subscriptions;  // subscription id -> channel
  std::uint32_t next_subscription = 0;
  std::map<std::string, Service> services;  // by name
  struct PendingCall {
    ServiceCallback done;
    WsClient::timer_ptr timeout;
  };
  std::map<std::uint32_t, PendingCall> pending_calls;
  std::uint32_t next_call = 1;

  mutable std::mutex stats_mutex;  // the counters below, read by stats()
  LinkState state = LinkState::Disconnected;
  std::map<std::string, TopicCounters> topics;
  std::uint64_t reconnects = 0;
  std::uint64_t protocol_errors = 0;

  void setState(LinkState s, const std::string& message) {
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      state = s;
    }
    if (callbacks.on_link_state) callbacks.on_link_state(s, message);
  }

  bool wanted(const std::string& topic) const {
    return settings.topics.empty() ||
           std::find(settings.topics.begin(), settings.topics.end(), topic) != settings.topics.end();
  }

  void sendText(const std::string& text) {
    if (open) static_cast<void>(connection->send(text, websocketpp::frame::opcode::text));
  }

  void connect() {
    if (stopping) return;
    const std::string uri = "ws://" + settings.host + ":" + std::to_string(settings.port) + "/";
    websocketpp::lib::error_code ec;
    WsClient::connection_ptr con = client.get_connection(uri, ec);
    if (ec) {
      setState(LinkState::Disconnected, uri + ": " + ec.message());
      scheduleReconnect();
      return;
    }
    con->add_subprotocol(std::string(kSubprotocol), ec);
    if (!settings.token.empty()) con->append_header("Authorization", "Bearer " + settings.token);
    connection = con;
    setState(LinkState::Connecting, "connecting to " + settings.host + ":" + std::to_string(settings.port));
    client.connect(con);
  }

  void scheduleReconnect() {
    if (stopping) return;
    backoff_s = backoff_s == 0.0 ? settings.reconnect_initial_s : std::min(2.0 * backoff_s, settings.reconnect_max_s);
    reconnect_timer =
        client.set_timer(static_cast<long>(backoff_s * 1000.0), [this](const websocketpp::lib::error_code& ec) {
          if (!ec) connect();
        });
  }

  void onOpen(Hdl hdl) {
    WsClient::connection_ptr con = client.get_con_from_hdl(hdl);
    // websocketpp's client does not record the server's choice (get_subprotocol() stays empty): read the header.
    if (con->get_response_header("Sec-WebSocket-Protocol") != kSubprotocol) {
      websocketpp::lib::error_code ec;
      con->close(websocketpp::close::status::protocol_error, "no subprotocol", ec);
      return;
    }
    open = true;
    backoff_s = 0.0;
    if (opened_once) {
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++reconnects;
    }
    opened_once = true;
    setState(LinkState::Connected, "connected to " + settings.host + ":" + std::to_string(settings.port));
  }

  void onLost(Hdl hdl, bool failed) {
    WsClient::connection_ptr con = client.get_con_from_hdl(hdl);
    if (con != connection) return;
    std::string message;
    if (failed) {
      const int http = static_cast<int>(con->get_response_code());
      message =
          "connection failed: " + (http != 0 && http != 101 ? "HTTP " + std::to_string(http) : con->get_ec().message());
    } else {
      message = "connection closed (" + std::to_string(con->get_remote_close_code()) +
                (con->get_remote_close_reason().empty() ? "" : " " + con->get_remote_close_reason()) + ")";
    }
    open = false;
    connection.reset();
    channels.clear();
    subscriptions.clear();
    services.clear();
    auto calls = std::move(pending_calls);
    pending_calls.clear();
    for (auto& [id, call] : calls) {
      if (call.timeout) call.timeout->cancel();
      call.done(Error("service call " + std::to_string(id) + ": " + message));
    }
    setState(LinkState::Disconnected, message);
    if (stopping) {
      if (stop_timer) stop_timer->cancel();
      return;
    }
    scheduleReconnect();
  }

  void onMessage(const WsClient::message_ptr& message) {
    const bool binary = message->get_opcode() == websocketpp::frame::opcode::binary;
    auto decoded = binary ? decodeServerBinary(message->get_payload()) : decodeServerText(message->get_payload());
    if (!decoded) {
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++protocol_errors;
      return;
    }
    std::visit([this](auto& m) { handle(m); }, *decoded);
  }

  void handle(const ServerInfo& info) {
    if (callbacks.on_server_info) callbacks.on_server_info(info);
  }
  void handle(const StatusMessage& status) {
    if (callbacks.on_status) callbacks.on_status(status);
  }
  void handle(const Advertise& advertise) {
    std::vector<Subscription> subscribe;
    for (const Channel& c : advertise.channels) {
      channels[c.id] = c;
      // A channel may be advertised twice (added while this client connected); spec, Subscribe: "A client may
      // only have one subscription for each channel at a time".
      const bool subscribed = std::any_of(subscriptions.begin(), subscriptions.end(),
                                          [&](const auto& entry) { return entry.second == c.id; });
      if (subscribed || !wanted(c.spec.topic)) continue;
      const std::uint32_t id = next_subscription++;
      subscriptions[id] = c.id;
      subscribe.push_back({id, c.id});
    }
    if (callbacks.on_advertise) callbacks.on_advertise(advertise.channels);
    if (!subscribe.empty()) sendText(encodeSubscribe(subscribe));
  }
  void handle(const Unadvertise& unadvertise) {
    for (const ChannelId id : unadvertise.channel_ids) {
      channels.erase(id);
      for (auto it = subscriptions.begin(); it != subscriptions.end();) {
        it = it->second == id ? subscriptions.erase(it) : std::next(it);
      }
    }
  }
  void handle(const AdvertiseServices& advertise) {
    for (const Service& s : advertise.services) services[s.spec.name] = s;
  }
  // The pending call's callback, taken out of the list (empty when the call is not pending: a late reply).
  ServiceCallback takeCall(std::uint32_t call_id) {
    const auto it = pending_calls.find(call_id);
    if (it == pending_calls.end()) return {};
    PendingCall call = std::move(it->second);
    pending_calls.erase(it);
    if (call.timeout) call.timeout->cancel();
    return std::move(call.done);
  }
  void handle(const ServiceCallFailure& failure) {
    if (ServiceCallback done = takeCall(failure.call_id)) done(Error(failure.message));
  }
  void handle(const ServiceCallResponse& response) {
    if (ServiceCallback done = takeCall(response.call_id)) done(response.payload);
  }
  void handle(const MessageData& data) {
    const auto sub = subscriptions.find(data.subscription_id);
    if (sub == subscriptions.end()) return;
    const auto channel = channels.find(sub->second);
    if (channel == channels.end()) return;
    const auto now_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
            .count();
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      TopicCounters& t = topics[channel->second.spec.topic];
      ++t.stats.messages;
      t.stats.bytes += data.payload.size();
      t.stats.last_latency_s = (static_cast<double>(now_ns) - static_cast<double>(data.log_time_ns)) * 1e-9;
      t.recent.push_back(SteadyClock::now());
      trim(t, t.recent.back());
    }
    if (callbacks.on_message) callbacks.on_message(channel->second, data.log_time_ns, data.payload);
  }

  void trim(TopicCounters& t, SteadyClock::time_point now) const {
    const auto window = std::chrono::duration<double>(settings.rate_window_s);
    while (!t.recent.empty() && now - t.recent.front() > window) t.recent.pop_front();
  }

  void call(const std::string& name, std::string payload, ServiceCallback done) {
    const auto it = services.find(name);
    if (!open) {
      done(Error("service '" + name + "': not connected"));
      return;
    }
    if (it == services.end()) {
      done(Error("service '" + name + "': not advertised by the server"));
      return;
    }
    const std::uint32_t call_id = next_call++;
    PendingCall& pending = pending_calls[call_id];
    pending.done = std::move(done);
    pending.timeout = client.set_timer(
        static_cast<long>(std::ceil(settings.service_timeout_s * 1000.0)),
        [this, call_id, name](const websocketpp::lib::error_code& ec) {
          if (ec) return;  // cancelled: replied or the link was lost
          if (ServiceCallback late = takeCall(call_id))
            late(Error("service " + name + ": no reply within " + formatSeconds(settings.service_timeout_s) + " s"));
        });
    const Service& service = it->second;
    static_cast<void>(
        connection->send(encodeCallService({service.id, call_id, service.spec.request.encoding, std::move(payload)}),
                         websocketpp::frame::opcode::binary));
  }

  void beginStop() {
    stopping = true;
    if (reconnect_timer) reconnect_timer->cancel();
    client.stop_perpetual();
    if (!connection) return;
    websocketpp::lib::error_code ec;
    connection->close(websocketpp::close::status::normal, "client stopping", ec);
    stop_timer = client.set_timer(static_cast<long>(kStopGrace.count()), [this](const websocketpp::lib::error_code& e) {
      if (!e && connection) {
        websocketpp::lib::error_code ignored;
        connection->terminate(ignored);
      }
    });
  }
};

Status LiveClientSettings::validate() const {
  if (host.empty()) return Error("host: empty");
  if (port == 0) return Error("port: 0 is not a port to connect to");
  if (!(reconnect_initial_s > 0.0)) return Error("reconnect_initial_s: must be positive");
  if (!(reconnect_max_s >= reconnect_initial_s)) return Error("reconnect_max_s: must be >= reconnect_initial_s");
  if (!(rate_window_s > 0.0)) return Error("rate_window_s: must be positive");
  if (max_message_bytes == 0) return Error("max_message_bytes: must be positive");
  if (!(service_timeout_s > 0.0) || !(service_timeout_s <= 86400.0))
    return Error("service_timeout_s: must be in (0, 86400]");
  return Status::ok();
}

LiveClient::LiveClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LiveClient::~LiveClient() { stop(); }

Result<std::unique_ptr<LiveClient>> LiveClient::start(const LiveClientSettings& settings, Callbacks callbacks) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  auto impl = std::make_unique<Impl>();
  impl->settings = settings;
  impl->callbacks = std::move(callbacks);
  WsClient& client = impl->client;
  client.clear_access_channels(websocketpp::log::alevel::all);
  client.clear_error_channels(websocketpp::log::elevel::all);
  websocketpp::lib::error_code ec;
  client.init_asio(ec);
  if (ec) return Error("cannot start the network layer: " + ec.message());
  client.set_max_message_size(settings.max_message_bytes);
  client.start_perpetual();
  Impl* self = impl.get();
  client.set_open_handler([self](Hdl hdl) { self->onOpen(hdl); });
  client.set_close_handler([self](Hdl hdl) { self->onLost(hdl, false); });
  client.set_fail_handler([self](Hdl hdl) { self->onLost(hdl, true); });
  client.set_message_handler([self](Hdl, WsClient::message_ptr m) { self->onMessage(m); });
  asio::post(client.get_io_service(), [self] { self->connect(); });
  impl->thread = std::thread([self] {
    for (;;) {
      try {
        self->client.run();
        return;
      } catch (const std::exception&) {
        // A callback threw; the connection state is websocketpp's own, so keep running.
        std::lock_guard<std::mutex> lock(self->stats_mutex);
        ++self->protocol_errors;
      }
    }
  });
  return std::unique_ptr<LiveClient>(new LiveClient(std::move(impl)));
}

void LiveClient::callService(const std::string& name, std::string payload, ServiceCallback done) {
  asio::post(impl_->client.get_io_service(),
             [impl = impl_.get(), name, payload = std::move(payload), done = std::move(done)]() mutable {
               impl->call(name, std::move(payload), std::move(done));
             });
}

LiveClientStats LiveClient::stats() const {
  std::lock_guard<std::mutex> lock(impl_->stats_mutex);
  LiveClientStats stats;
  stats.state = impl_->state;
  stats.reconnects = impl_->reconnects;
  stats.protocol_errors = impl_->protocol_errors;
  const auto now = SteadyClock::now();
  for (auto& [topic, counters] : impl_->topics) {
    impl_->trim(counters, now);
    LiveTopicStats t = counters.stats;
    t.rate_hz = static_cast<double>(counters.recent.size()) / impl_->settings.rate_window_s;
    stats.topics[topic] = t;
  }
  return stats;
}

void LiveClient::stop() {
  if (impl_->stopped.exchange(true)) return;
  asio::post(impl_->client.get_io_service(), [impl = impl_.get()] { impl->beginStop(); });
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace tilam::live

// LiveServer on websocketpp 0.8 over standalone asio: one io thread runs every handler, the pump timer and the
// work handed over by the public functions. The protocol is foxglove_protocol.h; the queue policy is the one the
// header describes.
//
// Memory per client: websocketpp's get_buffered_amount() counts the frames queued on a connection but not the
// batch already handed to the socket (write_frame pops every queued frame into one async write). Frames are
// queued only while the amount is below the limit, so the queued part and the in-flight batch are each at most
// limit + one frame, and the subscription queues hold at most depth frames each.
#include "tilam/live/live_server.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace tilam::live {
namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
namespace close_code = websocketpp::close::status;

// How long stop() waits for clients to answer the close handshake before it drops them.
constexpr auto kStopGrace = std::chrono::milliseconds(500);
// publish() calls not yet picked up by the server thread, at most; beyond that the oldest are dropped.
constexpr std::size_t kMaxInbox = 65536;

bool isLoopbackHost(const std::string& host) {
  if (host == "localhost") return true;
  asio::error_code ec;
  const auto address = asio::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

// Compares without an early exit, so that the time taken does not tell how much of a guess was right.
bool sameSecret(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The percent-decoded value of `key` in the query of a request target ("/path?a=1&token=x"), if present.
std::optional<std::string> queryValue(const std::string& resource, std::string_view key) {
  const auto q = resource.find('?');
  if (q == std::string::npos) return std::nullopt;
  std::string_view query(resource);
  query.remove_prefix(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    const auto eq = pair.find('=');
    if (pair.substr(0, eq) != key) continue;
    std::string value;
    const std::string_view raw = eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '%' && i + 2 < raw.size() && hexValue(raw[i + 1]) >= 0 && hexValue(raw[i + 2]) >= 0) {
        value += char(hexValue(raw[i + 1]) * 16 + hexValue(raw[i + 2]));
        i += 2;
      } else {
        value += raw[i] == '+' ? ' ' : raw[i];
      }
    }
    return value;
  }
  return std::nullopt;
}

struct QueuedMessage {
  std::uint64_t sequence = 0;  // publish order, to send the oldest first across subscriptions
  std::uint64_t log_time_ns = 0;
  std::shared_ptr<const std::string> payload;
};

struct ClientSubscription {
  ChannelId channel = 0;
  std::deque<QueuedMessage> queue;
};

struct ClientState {
  WsServer::connection_ptr connection;
  std::string address;
  std::map<std::uint32_t, ClientSubscription> subscriptions;  // by the client's subscription id
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
  std::size_t buffered = 0;
  std::size_t max_buffered = 0;
  bool closing = false;
};

struct ChannelState {
  Channel channel;
  ChannelOptions options;
  std::optional<QueuedMessage> last;  // latched channels only
};

struct ServiceState {
  Service service;
  LiveServer::AsyncServiceHandler handler;
};

// What a late reply needs to reach the server thread: the io service while the server runs, null after stop().
struct ReplyGate {
  std::mutex mutex;
  asio::io_service* io = nullptr;
  std::function<void(Hdl, std::string text, bool binary)> send;  // runs on the server thread
};

struct Published {
  ChannelId channel;
  QueuedMessage message;
};

}  // namespace

struct LiveServer::Impl {
  LiveServerSettings settings;
  EventCallback on_event;
  WsServer server;
  std::thread thread;
  std::uint16_t port = 0;
  std::string session_id;
  std::unique_ptr<asio::steady_timer> pump_timer;
  std::unique_ptr<asio::steady_timer> stop_timer;
  std::atomic<bool> stopped{false};
  bool stopping = false;  // server thread only

  // Everything below; recursive because websocketpp may call a handler from inside a call made in another.
  mutable std::recursive_mutex mutex;
  std::map<ChannelId, ChannelState> channels;
  ChannelId next_channel = 1;
  std::map<ServiceId, ServiceState> services;
  ServiceId next_service = 1;
  std::map<Hdl, ClientState, std::owner_less<Hdl>> clients;
  std::uint64_t refused = 0;
  std::uint64_t protocol_errors = 0;
  std::uint64_t published = 0;
  std::uint64_t sequence = 0;

  std::shared_ptr<ReplyGate> reply_gate = std::make_shared<ReplyGate>();

  std::mutex inbox_mutex;  // publish()'s hand-over, held for a push or a swap only
  std::deque<Published> inbox;

  void emit(LiveServerEvent::Kind kind, const std::string& address, std::string message) {
    if (on_event) on_event(LiveServerEvent{kind, address, std::move(message)});
  }

  void sendText(ClientState& client, const std::string& text) {
    static_cast<void>(client.connection->send(text, websocketpp::frame::opcode::text));
  }

  void broadcastText(const std::string& text) {
    for (auto& [hdl, client] : clients) {
      if (!client.closing) sendText(client, text);
    }
  }

  // A malformed message: tell the client why, then close its connection (spec gives no error reply; the status
  // message is the protocol's way to tell the user). The close reason is fixed text: close reasons must be valid
  // UTF-8 and short, the status message is neither limited.
  void protocolError(ClientState& client, const std::string& message) {
    ++protocol_errors;
    emit(LiveServerEvent::Kind::ProtocolError, client.address, message);
    if (client.closing) return;
    sendText(client, encodeStatus({StatusLevel::Error, message, ""}));
    client.closing = true;
    websocketpp::lib::error_code ec;
    client.connection->close(close_code::protocol_error, "protocol error", ec);
  }

  void updateBuffered(ClientState& client) {
    client.buffered = client.connection->get_buffered_amount();
    client.max_buffered = std::max(client.max_buffered, client.buffered);
  }

  // Sends queued messages, oldest first, while the connection's unsent bytes are below the limit.
  void pump(ClientState& client) {
    if (client.closing) return;
    for (;;) {
      updateBuffered(client);
      if (client.buffered >= settings.max_buffered_bytes_per_client) return;
      std::uint32_t best_id = 0;
      ClientSubscription* best = nullptr;
      for (auto& [id, sub] : client.subscriptions) {
        if (!sub.queue.empty() && (best == nullptr || sub.queue.front().sequence < best->queue.front().sequence)) {
          best = &sub;
          best_id = id;
        }
      }
      if (best == nullptr) return;
      const QueuedMessage message = std::move(best->queue.front());
      best->queue.pop_front();
      if (client.connection->send(encodeMessageData(best_id, message.log_time_ns, *message.payload),
                                  websocketpp::frame::opcode::binary)) {
        return;
      }
      ++client.sent;
    }
  }

  void enqueue(ClientState& client, ClientSubscription& sub, const QueuedMessage& message, std::size_t depth) {
    while (sub.queue.size() >= depth) {
      sub.queue.pop_front();
      ++client.dropped;
    }
    sub.queue.push_back(message);
  }

  void drainInbox() {
    std::deque<Published> batch;
    {
      std::lock_guard<std::mutex> lock(inbox_mutex);
      batch.swap(inbox);
    }
    if (batch.empty()) return;
    std::lock_guard<std::recursive_mutex> lock(mutex);
    for (Published& p : batch) {
      ++published;
      const auto channel = channels.find(p.channel);
      if (channel == channels.end()) continue;
      p.message.sequence = ++sequence;
      if (channel->second.options.latched) channel->second.last = p.message;
      for (auto& [hdl, client] : clients) {
        bool queued = false;
        for (auto& [id, sub] : client.subscriptions) {
          if (sub.channel != p.channel) continue;
          enqueue(client, sub, p.message, channel->second.options.queue_depth);
          queued = true;
        }
        if (queued) pump(client);
      }
    }
  }

  void armPumpTimer() {
    pump_timer->expires_after(std::chrono::milliseconds(settings.pump_interval_ms));
    pump_timer->async_wait([this](const asio::error_code& ec) {
      if (ec || stopping) return;
      drainInbox();
      {
        std::lock_guard<std::recursive_mutex> lock(mutex);
        for (auto& [hdl, client] : clients) pump(client);
      }
      armPumpTimer();
    });
  }

  // ---- handshake and connection handlers ----

  bool onValidate(Hdl hdl) {
    WsServer::connection_ptr con = server.get_con_from_hdl(hdl);
    std::lock_guard<std::recursive_mutex> lock(mutex);
    const std::string address = con->get_remote_endpoint();
    const auto& offered = con->get_requested_subprotocols();
    if (std::find(offered.begin(), offered.end(), std::string(kSubprotocol)) == offered.end()) {
      ++refused;
      con->set_status(websocketpp::http::status_code::bad_request);
      emit(LiveServerEvent::Kind::ConnectionRefused, address,
           "the client did not offer the subprotocol " + std::string(kSubprotocol));
      return false;
    }
    if (!settings.token.empty()) {
      bool authorized = false;
      const std::string header = con->get_request_header("Authorization");
      constexpr std::string_view kBearer = "Bearer ";
      if (header.size() > kBearer.size() && header.compare(0, kBearer.size(), kBearer) == 0) {
        authorized = sameSecret(std::string_view(header).substr(kBearer.size()), settings.token);
      }
      if (!authorized) {
        const auto query_token = queryValue(con->get_resource(), "token");
        authorized = query_token && sameSecret(*query_token, settings.token);
      }
      if (!authorized) {
        ++refused;
        con->set_status(websocketpp::http::status_code::unauthorized);
        emit(LiveServerEvent::Kind::ConnectionRefused, address, "missing or wrong token");
        return false;
      }
    }
    websocketpp::lib::error_code ec;
    con->select_subprotocol(std::string(kSubprotocol), ec);
    return !ec;
  }

  void onOpen(Hdl hdl) {
    std::lock_guard<std::recursive_mutex> lock(mutex);
    ClientState client;
    client.connection = server.get_con_from_hdl(hdl);
    client.address = client.connection->get_remote_endpoint();
    if (stopping) {
      websocketpp::lib::error_code ec;
      client.connection->close(close_code::going_away, "server stopping", ec);
      return;
    }
    ServerInfo info;
    info.name = settings.name;
    info.capabilities = {"services"};
    info.supported_encodings = {"json", "protobuf"};
    info.session_id = session_id;
    sendText(client, encodeServerInfo(info));
    std::vector<Channel> all;
    for (const auto& [id, channel] : channels) all.push_back(channel.channel);
    sendText(client, encodeAdvertise(all));  // spec: at least one advertise on connection
    if (!services.empty()) {
      std::vector<Service> all_services;
      for (const auto& [id, service] : services) all_services.push_back(service.service);
      sendText(client, encodeAdvertiseServices(all_services));
    }
    const std::string address = client.address;
    clients.emplace(hdl, std::move(client));
    emit(LiveServerEvent::Kind::ClientConnected, address, "connected");
  }

  void onClosed(Hdl hdl) {
    std::lock_guard<std::recursive_mutex> lock(mutex);
    const auto it = clients.find(hdl);
    if (it == clients.end()) return;
    const WsServer::connection_ptr con = it->second.connection;
    if (con->get_local_close_code() == close_code::message_too_big) {
      ++protocol_errors;
      emit(LiveServerEvent::Kind::ProtocolError, it->second.address,
           "message larger than " + std::to_string(settings.max_client_message_bytes) + " bytes");
    }
    const std::string address = it->second.address;
    clients.erase(it);
    emit(LiveServerEvent::Kind::ClientDisconnected, address, "disconnected");
    if (stopping && clients.empty() && stop_timer) stop_timer->cancel();
  }

  void onMessage(Hdl hdl, const WsServer::message_ptr& message) {
    std::lock_guard<std::recursive_mutex> lock(mutex);
    const auto it = clients.find(hdl);
    if (it == clients.end() || it->second.closing) return;
    ClientState& client = it->second;
    const bool binary = message->get_opcode() == websocketpp::frame::opcode::binary;
    const std::string& payload = message->get_payload();
    auto decoded = binary ? decodeClientBinary(payload) : decodeClientText(payload);
    if (!decoded) {
      protocolError(client, decoded.message());
      return;
    }
    std::visit([&](auto& m) { handle(client, m); }, *decoded);
  }

  void handle(ClientState& client, const Subscribe& subscribe) {
    for (std::size_t i = 0; i < subscribe.subscriptions.size(); ++i) {
      const Subscription& s = subscribe.subscriptions[i];
      const auto channel = channels.find(s.channel_id);
      if (channel == channels.end()) {
        protocolError(client, "subscribe: subscriptions[" + std::to_string(i) + "].channelId: unknown channel " +
                                  std::to_string(s.channel_id));
        return;
      }
      if (client.subscriptions.count(s.id) != 0) {
        // spec, Subscribe: "The server may ignore subscriptions that attempt to reuse an id (and send an error
        // status message)".
        sendText(client, encodeStatus({StatusLevel::Error,
                                       "subscribe: subscriptions[" + std::to_string(i) + "].id: subscription " +
                                           std::to_string(s.id) + " is already active; ignored",
                                       ""}));
        continue;
      }
      ClientSubscription& sub = client.subscriptions[s.id];
      sub.channel = s.channel_id;
      if (channel->second.last) enqueue(client, sub, *channel->second.last, channel->second.options.queue_depth);
    }
    pump(client);
  }

  void handle(ClientState& client, const Unsubscribe& unsubscribe) {
    for (const std::uint32_t id : unsubscribe.subscription_ids) {
      if (client.subscriptions.erase(id) == 0) {
        sendText(client, encodeStatus({StatusLevel::Warning,
                                       "unsubscribe: subscription " + std::to_string(id) + " is not active", ""}));
      }
    }
  }

  void handle(ClientState& client, const CallService& call) {
    const auto it = services.find(call.service_id);
    if (it == services.end()) {
      sendText(client, encodeServiceCallFailure(
                           {call.service_id, call.call_id, "unknown service id " + std::to_string(call.service_id)}));
      return;
    }
    const ServiceMessageSpec& request = it->second.service.spec.request;
    if (!request.encoding.empty() && call.encoding != request.encoding) {
      sendText(client, encodeServiceCallFailure({call.service_id, call.call_id,
                                                 "service '" + it->second.service.spec.name + "' expects encoding '" +
                                                     request.encoding + "', the call has '" + call.encoding + "'"}));
      return;
    }
    // The responder encodes the reply on the caller's thread and hands it to the server thread through the
    // gate; the first reply wins.
    auto replied = std::make_shared<std::atomic<bool>>(false);
    LiveServer::ServiceResponder respond = [gate = reply_gate, hdl = Hdl(client.connection), replied,
                                            service_id = call.service_id, call_id = call.call_id,
                                            encoding = call.encoding](ServiceReply reply) {
      if (replied->exchange(true)) return;
      // spec, Service Call Response: "encoding, same encoding that was used for the request".
      std::string text = reply.ok ? encodeServiceCallResponse(service_id, call_id, encoding, reply.payload)
                                  : encodeServiceCallFailure({service_id, call_id, reply.payload});
      std::lock_guard<std::mutex> lock(gate->mutex);
      if (!gate->io) return;
      asio::post(*gate->io, [gate, hdl, text = std::move(text), binary = reply.ok]() mutable {
        gate->send(hdl, std::move(text), binary);
      });
    };
    try {
      it->second.handler(call.payload, respond);
    } catch (const std::exception& e) {
      respond(ServiceReply::failure(std::string("service handler failed: ") + e.what()));
    }
  }

  // A service reply, on the server thread: dropped when its client has gone or is closing.
  void sendReply(Hdl hdl, const std::string& text, bool binary) {
    std::lock_guard<std::recursive_mutex> lock(mutex);
    const auto it = clients.find(hdl);
    if (it == clients.end() || it->second.closing) return;
    static_cast<void>(it->second.connection->send(
        text, binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text));
  }

  void closeReplyGate() {
    std::lock_guard<std::mutex> lock(reply_gate->mutex);
    reply_gate->io = nullptr;
  }

  void beginStop() {
    stopping = true;
    closeReplyGate();
    pump_timer->cancel();
    websocketpp::lib::error_code ec;
    server.stop_listening(ec);
    std::lock_guard<std::recursive_mutex> lock(mutex);
    for (auto& [hdl, client] : clients) {
      client.closing = true;
      client.connection->close(close_code::going_away, "server stopping", ec);
    }
    if (clients.empty()) return;
    stop_timer = std::make_unique<asio::steady_timer>(server.get_io_service());
    stop_timer->expires_after(kStopGrace);
    stop_timer->async_wait([this](const asio::error_code&) {
      std::vector<WsServer::connection_ptr> remaining;
      {
        std::lock_guard<std::recursive_mutex> inner(mutex);
        for (auto& [hdl, client] : clients) remaining.push_back(client.connection);
      }
      for (const auto& con : remaining) {
        websocketpp::lib::error_code ignored;
        con->terminate(ignored);
      }
    });
  }

  void run() {
    for (;;) {
      try {
        server.run();
        return;
      } catch (const std::exception&) {
        // A handler threw (a bug outside this file, e.g. in a service handler's allocation); keep serving.
        std::lock_guard<std::recursive_mutex> lock(mutex);
        ++protocol_errors;
      }
    }
  }
};

Status LiveServerSettings::validate() const {
  const std::string address = host + ":" + std::to_string(port);
  if (host.empty()) return Error("host: empty");
  if (token.empty() && !isLoopbackHost(host)) {
    return Error("--token is required to listen on " + address + " (not a loopback address)");
  }
  if (max_client_message_bytes < 1024) {
    return Error("max_client_message_bytes: " + std::to_string(max_client_message_bytes) + " is below 1024");
  }
  if (max_buffered_bytes_per_client == 0) return Error("max_buffered_bytes_per_client: must be positive");
  if (pump_interval_ms < 1 || pump_interval_ms > 1000) {
    return Error("pump_interval_ms: " + std::to_string(pump_interval_ms) + " is outside 1..1000");
  }
  return Status::ok();
}

LiveServer::LiveServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LiveServer::~LiveServer() { stop(); }

Result<std::unique_ptr<LiveServer>> LiveServer::start(const LiveServerSettings& settings, EventCallback on_event) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  auto impl = std::make_unique<Impl>();
  impl->settings = settings;
  impl->on_event = std::move(on_event);
  impl->session_id = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  const std::string address = settings.host + ":" + std::to_string(settings.port);
  WsServer& server = impl->server;
  server.clear_access_channels(websocketpp::log::alevel::all);
  server.clear_error_channels(websocketpp::log::elevel::all);
  websocketpp::lib::error_code ec;
  server.init_asio(ec);
  if (ec) return Error(address + ": cannot start the network layer: " + ec.message());
  server.set_reuse_addr(true);
  server.set_max_message_size(settings.max_client_message_bytes);
  Impl* self = impl.get();
  server.set_validate_handler([self](Hdl hdl) { return self->onValidate(hdl); });
  server.set_open_handler([self](Hdl hdl) { self->onOpen(hdl); });
  server.set_close_handler([self](Hdl hdl) { self->onClosed(hdl); });
  server.set_fail_handler([self](Hdl hdl) { self->onClosed(hdl); });
  server.set_message_handler([self](Hdl hdl, WsServer::message_ptr m) { self->onMessage(hdl, m); });
  server.listen(settings.host, std::to_string(settings.port), ec);
  if (ec) return Error(address + ": cannot listen: " + ec.message());
  server.start_accept(ec);
  if (ec) return Error(address + ": cannot accept connections: " + ec.message());
  asio::error_code endpoint_ec;
  impl->port = server.get_local_endpoint(endpoint_ec).port();
  if (endpoint_ec) return Error(address + ": cannot read the bound port: " + endpoint_ec.message());
  impl->pump_timer = std::make_unique<asio::steady_timer>(server.get_io_service());
  impl->armPumpTimer();
  impl->reply_gate->io = &server.get_io_service();
  impl->reply_gate->send = [self](Hdl hdl, std::string text, bool binary) { self->sendReply(hdl, text, binary); };
  impl->thread = std::thread([self] { self->run(); });
  return std::unique_ptr<LiveServer>(new LiveServer(std::move(impl)));
}

std::uint16_t LiveServer::port() const { return impl_->port; }

ChannelId LiveServer::addChannel(ChannelSpec spec, ChannelOptions options) {
  if (options.queue_depth == 0) throw std::invalid_argument("LiveServer::addChannel: queue_depth must be >= 1");
  std::lock_guard<std::recursive_mutex> lock(impl_->mutex);
  const ChannelId id = impl_->next_channel++;
  impl_->channels[id] = ChannelState{Channel{id, std::move(spec)}, options, std::nullopt};
  asio::post(impl_->server.get_io_service(), [impl = impl_.get(), id] {
    std::lock_guard<std::recursive_mutex> inner(impl->mutex);
    impl->broadcastText(encodeAdvertise({impl->channels.at(id).channel}));
  });
  return id;
}

void LiveServer::publish(ChannelId channel, std::uint64_t log_time_ns, std::string payload) {
  Published p{channel, QueuedMessage{0, log_time_ns, std::make_shared<const std::string>(std::move(payload))}};
  bool was_empty = false;
  {
    std::lock_guard<std::mutex> lock(impl_->inbox_mutex);
    was_empty = impl_->inbox.empty();
    impl_->inbox.push_back(std::move(p));
    if (impl_->inbox.size() > kMaxInbox) impl_->inbox.pop_front();
  }
  if (was_empty) asio::post(impl_->server.get_io_service(), [impl = impl_.get()] { impl->drainInbox(); });
}

ServiceId LiveServer::addService(ServiceSpec spec, ServiceHandler handler) {
  return addAsyncService(std::move(spec),
                         [handler = std::move(handler)](std::string_view request, const ServiceResponder& reply) {
                           reply(handler(request));
                         });
}

ServiceId LiveServer::addAsyncService(ServiceSpec spec, AsyncServiceHandler handler) {
  std::lock_guard<std::recursive_mutex> lock(impl_->mutex);
  const ServiceId id = impl_->next_service++;
  impl_->services[id] = ServiceState{Service{id, std::move(spec)}, std::move(handler)};
  asio::post(impl_->server.get_io_service(), [impl = impl_.get(), id] {
    std::lock_guard<std::recursive_mutex> inner(impl->mutex);
    impl->broadcastText(encodeAdvertiseServices({impl->services.at(id).service}));
  });
  return id;
}

void LiveServer::broadcastStatus(StatusLevel level, std::string message) {
  asio::post(impl_->server.get_io_service(), [impl = impl_.get(), text = encodeStatus({level, message, ""})] {
    std::lock_guard<std::recursive_mutex> lock(impl->mutex);
    impl->broadcastText(text);
  });
}

LiveServerStats LiveServer::stats() const {
  std::lock_guard<std::recursive_mutex> lock(impl_->mutex);
  LiveServerStats stats;
  for (const auto& [hdl, client] : impl_->clients) {
    stats.clients.push_back(LiveServerClientStats{client.address, client.subscriptions.size(), client.sent,
                                                  client.dropped, client.buffered, client.max_buffered});
  }
  stats.refused_connections = impl_->refused;
  stats.protocol_errors = impl_->protocol_errors;
  stats.messages_published = impl_->published;
  return stats;
}

void LiveServer::stop() {
  if (impl_->stopped.exchange(true)) return;
  impl_->closeReplyGate();
  asio::post(impl_->server.get_io_service(), [impl = impl_.get()] { impl->beginStop(); });
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace tilam::live

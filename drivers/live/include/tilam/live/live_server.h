#pragma once
// LiveServer: a Foxglove WebSocket protocol v1 server (foxglove_protocol.h) that streams channels to any
// number of clients (Foxglove viewers, the npm ws-protocol client, LiveClient).
//
// Threading: the server runs its own thread (websocketpp on asio). Every public member function is
// thread-safe. publish() only hands the message over (a short lock, no I/O) and never waits for a client.
// Service handlers and the event callback run on the server thread and must return quickly; a service whose work
// takes longer is added with addAsyncService and replies later, from any thread.
//
// Queue policy: per client and subscription a queue of at most the channel's queue_depth messages; when it is
// full the oldest is dropped (a slow client loses stale frames, counted in its stats). The server thread sends
// queued messages, oldest first, while the client's unsent bytes are below max_buffered_bytes_per_client
// (checked on every publish and every pump_interval_ms), so a client costs at most that plus depth x message
// size, and a stalled client never slows publish() or the other clients. A latched channel keeps its last
// message and queues it at once for every new subscriber.
//
// Access: with a token set, a connection must carry it as "Authorization: Bearer <token>" or as the URL query
// "?token=<token>" (browsers cannot set headers); otherwise the handshake is refused with HTTP 401. The server
// prints nothing; stats() and the event callback report what happened, never the token.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/live/foxglove_protocol.h"

namespace tilam::live {

/// Where and how the server listens.
struct LiveServerSettings {
  std::string host = "127.0.0.1";                               ///< address to bind; non-loopback needs a token
  std::uint16_t port = 8765;                                    ///< 0 = an ephemeral port (see LiveServer::port())
  std::string token;                                            ///< "" = no access check (loopback only)
  std::string name = "tilam-robot";                             ///< serverInfo.name
  std::size_t max_client_message_bytes = 64 * 1024;             ///< larger client messages close with 1009
  std::size_t max_buffered_bytes_per_client = 8 * 1024 * 1024;  ///< stop sending to a client above this
  int pump_interval_ms = 5;                                     ///< how often queued messages are retried

  /// Refuses a bad field; a non-loopback host without a token is refused.
  Status validate() const;
};

/// How a channel is queued (see the queue policy above).
struct ChannelOptions {
  bool latched = false;         ///< keep the last message for new subscribers
  std::size_t queue_depth = 1;  ///< messages queued per subscriber before the oldest is dropped (>= 1)
};

/// The outcome of a service call: a response payload, or an error message sent as serviceCallFailure.
struct ServiceReply {
  bool ok = true;
  std::string payload;  ///< the response (ok) or the error message (not ok)

  static ServiceReply success(std::string response) { return {true, std::move(response)}; }
  static ServiceReply failure(std::string message) { return {false, std::move(message)}; }
};

/// One connected client, as stats() sees it.
struct LiveServerClientStats {
  std::string address;                 ///< remote "ip:port"
  std::size_t subscriptions = 0;       ///< active subscriptions
  std::uint64_t messages_sent = 0;     ///< Message Data frames handed to the socket
  std::uint64_t messages_dropped = 0;  ///< dropped from a full queue
  std::size_t buffered_bytes = 0;      ///< bytes handed to the socket but not yet written
  std::size_t max_buffered_bytes = 0;  ///< the largest buffered_bytes seen
};

/// A snapshot of the server.
struct LiveServerStats {
  std::vector<LiveServerClientStats> clients;  ///< connected clients
  std::uint64_t refused_connections = 0;       ///< handshakes refused (token, subprotocol)
  std::uint64_t protocol_errors = 0;           ///< connections closed for a malformed or oversized message
  std::uint64_t messages_published = 0;        ///< publish() calls processed
};

/// Something the application may want to log; `message` never contains the token.
struct LiveServerEvent {
  enum class Kind { ClientConnected, ClientDisconnected, ConnectionRefused, ProtocolError };
  Kind kind;
  std::string address;  ///< the remote "ip:port"
  std::string message;
};

/// The server; see the file comment for threading, queueing and access.
class LiveServer {
 public:
  using EventCallback = std::function<void(const LiveServerEvent&)>;
  using ServiceHandler = std::function<ServiceReply(std::string_view request)>;
  /// Sends the reply of one call, from any thread, at any time: the first call sends it, later ones are ignored.
  /// A reply for a client that has gone, or after stop(), is dropped. Never blocks (the send is handed to the
  /// server thread).
  using ServiceResponder = std::function<void(ServiceReply reply)>;
  /// A service whose reply may come later: it gets the request and the responder for this call. A handler that
  /// throws before replying replies with a failure naming the exception.
  using AsyncServiceHandler = std::function<void(std::string_view request, ServiceResponder reply)>;

  /// Validates the settings, binds and starts the server thread. Errors name the address ("127.0.0.1:8765:
  /// address in use"). `on_event` (optional) is called on the server thread.
  static Result<std::unique_ptr<LiveServer>> start(const LiveServerSettings& settings, EventCallback on_event = {});

  ~LiveServer();
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  /// The bound port (the ephemeral one when settings.port was 0).
  std::uint16_t port() const;

  /// Adds a channel and advertises it to connected clients; thread-safe. Throws std::invalid_argument for a
  /// queue_depth of 0.
  ChannelId addChannel(ChannelSpec spec, ChannelOptions options = {});

  /// Queues one message for every subscriber of `channel`; thread-safe, non-blocking, O(1) on the caller's
  /// thread (the payload is shared by all clients). Unknown channel ids are ignored.
  void publish(ChannelId channel, std::uint64_t log_time_ns, std::string payload);

  /// Adds a service and advertises it; `handler` runs on the server thread. Thread-safe.
  ServiceId addService(ServiceSpec spec, ServiceHandler handler);
  /// The same for a service that replies through its responder, now or later (several calls may be in flight).
  ServiceId addAsyncService(ServiceSpec spec, AsyncServiceHandler handler);

  /// Sends a status message to every connected client; thread-safe.
  void broadcastStatus(StatusLevel level, std::string message);

  /// A snapshot of the clients and counters; thread-safe.
  LiveServerStats stats() const;

  /// Closes every connection with 1001 (going away), waiting at most 0.5 s for the close handshakes, and joins
  /// the server thread. Idempotent; not from a service handler or the event callback.
  void stop();

 private:
  struct Impl;
  explicit LiveServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam::live

#pragma once
// LiveClient: a Foxglove WebSocket protocol v1 client (foxglove_protocol.h) for LiveServer or any server of the
// protocol. It connects to ws://host:port with the subprotocol foxglove.websocket.v1 (and the token as
// "Authorization: Bearer <token>"), reconnects after a loss with a doubling back-off, and subscribes to the
// topics it is asked for (or all) as channels are advertised, again after every reconnect.
//
// Threading: the client runs its own thread (websocketpp on asio). Every callback is called on that thread, one
// at a time, and must return quickly; a callback must not call stop(). The public member functions are
// thread-safe.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/live/foxglove_protocol.h"

namespace tilam::live {

/// Where to connect and how to retry.
struct LiveClientSettings {
  std::string host = "127.0.0.1";
  std::uint16_t port = 8765;
  std::string token;                                  ///< "" = none sent
  std::vector<std::string> topics;                    ///< topics to subscribe to; empty = every advertised channel
  double reconnect_initial_s = 0.25;                  ///< first retry delay after a loss or a failed attempt
  double reconnect_max_s = 5.0;                       ///< the delay doubles up to this
  double rate_window_s = 2.0;                         ///< receive rates are averaged over this window
  std::size_t max_message_bytes = 256 * 1024 * 1024;  ///< larger server messages close the connection
  double service_timeout_s = 10.0;                    ///< a service call without a reply by then fails

  /// Refuses a bad field.
  Status validate() const;
};

/// The state of the link.
enum class LinkState { Connecting, Connected, Disconnected };

/// Per topic receive counters.
struct LiveTopicStats {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;      ///< payload bytes
  double rate_hz = 0.0;         ///< messages per second over the last rate_window_s
  double last_latency_s = 0.0;  ///< receive wall time - log time of the last message
};

/// A snapshot of the client. Latency is the receive wall-clock time minus the message's log time: meaningful
/// only when both ends' clocks agree (always on loopback; across machines only with synchronised clocks).
struct LiveClientStats {
  LinkState state = LinkState::Disconnected;
  std::map<std::string, LiveTopicStats> topics;  ///< by topic
  std::uint64_t reconnects = 0;                  ///< connections opened after the first
  std::uint64_t protocol_errors = 0;             ///< server messages that did not decode (ignored)
};

/// The client; see the file comment for threading.
class LiveClient {
 public:
  /// The callbacks; any may be empty. All run on the client thread.
  struct Callbacks {
    std::function<void(LinkState, const std::string& message)> on_link_state;
    std::function<void(const ServerInfo&)> on_server_info;
    std::function<void(const std::vector<Channel>&)> on_advertise;
    std::function<void(const Channel&, std::uint64_t log_time_ns, std::string_view payload)> on_message;
    std::function<void(const StatusMessage&)> on_status;
  };
  using ServiceCallback = std::function<void(Result<std::string>)>;

  /// Validates the settings and starts connecting (in the background: failures show in on_link_state).
  static Result<std::unique_ptr<LiveClient>> start(const LiveClientSettings& settings, Callbacks callbacks);

  ~LiveClient();
  LiveClient(const LiveClient&) = delete;
  LiveClient& operator=(const LiveClient&) = delete;

  /// Calls the advertised service `name` with `payload` (in its request encoding); `done` gets the response
  /// payload or an error (unknown service, serviceCallFailure's message, the link lost before the reply, or
  /// "service NAME: no reply within N s" after settings.service_timeout_s; a reply after that is ignored), once,
  /// on the client thread.
  void callService(const std::string& name, std::string payload, ServiceCallback done);

  /// A snapshot; thread-safe.
  LiveClientStats stats() const;

  /// Closes the connection (1000 normal) and joins the client thread. Idempotent; not from a callback.
  void stop();

 private:
  struct Impl;
  explicit LiveClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam::live

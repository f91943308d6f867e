#pragma once
// A minimal WebSocket client on a blocking POSIX socket, written from RFC 6455 for the tests: it can send what
// a real client would not (garbage, oversized frames), refuse to read (a stalled client) and see the HTTP status
// of a refused handshake. Every read has a deadline. Loopback only.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace tilam::live::test {

/// One received frame (unfragmented; the server never fragments).
struct RawFrame {
  int opcode = 0;  ///< 1 text, 2 binary, 8 close
  std::string payload;
  /// For a close frame: the status code in it, or -1.
  int closeCode() const;
};

class RawWebSocket {
 public:
  struct Options {
    std::string resource = "/";
    std::string extra_headers;      ///< whole header lines, each ending in "\r\n"
    bool offer_subprotocol = true;  ///< send Sec-WebSocket-Protocol: foxglove.websocket.v1
    int receive_buffer_bytes = 0;   ///< SO_RCVBUF before connecting; 0 = the default
  };

  /// Connects to 127.0.0.1:port and performs the handshake; nullptr when the TCP connection fails.
  static std::unique_ptr<RawWebSocket> connect(std::uint16_t port, const Options& options);
  ~RawWebSocket();

  /// The HTTP status of the handshake response (101 = upgraded), 0 if none arrived within the deadline.
  int httpStatus() const { return status_; }
  /// The response's header block.
  const std::string& responseHeaders() const { return headers_; }
  /// "127.0.0.1:<local port>", as the server sees this client.
  std::string localAddress() const;

  /// Sends one masked frame; false on a socket error.
  bool send(int opcode, const std::string& payload);
  /// The next frame, or nothing when the deadline passes or the connection ends first.
  std::optional<RawFrame> read(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  /// Reads frames until a close frame (returns its code) or the end of the connection or the deadline (-1).
  int readUntilClose(std::chrono::milliseconds timeout = std::chrono::seconds(10));

 private:
  explicit RawWebSocket(int fd) : fd_(fd) {}
  bool readExact(char* out, std::size_t n, std::chrono::steady_clock::time_point deadline);

  int fd_ = -1;
  int status_ = 0;
  std::string headers_;
};

}  // namespace tilam::live::test

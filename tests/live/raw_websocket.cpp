#include "raw_websocket.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace tilam::live::test {

int RawFrame::closeCode() const {
  if (opcode != 8 || payload.size() < 2) return -1;
  return (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1]);
}

std::unique_ptr<RawWebSocket> RawWebSocket::connect(std::uint16_t port, const Options& options) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return nullptr;
  if (options.receive_buffer_bytes > 0) {
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof(int));
  }
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return nullptr;
  }
  std::unique_ptr<RawWebSocket> ws(new RawWebSocket(fd));
  std::string request = "GET " + options.resource + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                        "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
  if (options.offer_subprotocol) request += "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n";
  request += options.extra_headers + "\r\n";
  if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) return ws;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::string response;
  char c = 0;
  while (response.find("\r\n\r\n") == std::string::npos && ws->readExact(&c, 1, deadline)) response += c;
  if (response.rfind("HTTP/1.1 ", 0) == 0 && response.size() > 12) ws->status_ = std::stoi(response.substr(9, 3));
  ws->headers_ = response;
  return ws;
}

RawWebSocket::~RawWebSocket() {
  if (fd_ >= 0) ::close(fd_);
}

std::string RawWebSocket::localAddress() const {
  sockaddr_in addr{};
  socklen_t len = sizeof(addr);
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  return "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
}

bool RawWebSocket::send(int opcode, const std::string& payload) {
  std::string frame;
  frame += char(0x80 | opcode);
  if (payload.size() < 126) {
    frame += char(0x80 | payload.size());
  } else if (payload.size() <= 0xFFFF) {
    frame += char(0x80 | 126);
    frame += char((payload.size() >> 8) & 0xFF);
    frame += char(payload.size() & 0xFF);
  } else {
    frame += char(0x80 | 127);
    for (int i = 7; i >= 0; --i) frame += char((static_cast<std::uint64_t>(payload.size()) >> (8 * i)) & 0xFF);
  }
  const char mask[4] = {0x12, 0x34, 0x56, 0x78};
  frame.append(mask, 4);
  for (std::size_t i = 0; i < payload.size(); ++i) frame += char(payload[i] ^ mask[i % 4]);
  std::size_t sent = 0;
  while (sent < frame.size()) {
    const ssize_t n = ::send(fd_, frame.data() + sent, frame.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

bool RawWebSocket::readExact(char* out, std::size_t n, std::chrono::steady_clock::time_point deadline) {
  std::size_t got = 0;
  while (got < n) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    const ssize_t r = ::recv(fd_, out + got, n - got, 0);
    if (r <= 0) return false;
    got += static_cast<std::size_t>(r);
  }
  return true;
}

std::optional<RawFrame> RawWebSocket::read(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  unsigned char head[2];
  if (!readExact(reinterpret_cast<char*>(head), 2, deadline)) return std::nullopt;
  std::uint64_t length = head[1] & 0x7F;
  if (length == 126 || length == 127) {
    unsigned char ext[8];
    const std::size_t n = length == 126 ? 2 : 8;
    if (!readExact(reinterpret_cast<char*>(ext), n, deadline)) return std::nullopt;
    length = 0;
    for (std::size_t i = 0; i < n; ++i) length = length << 8 | ext[i];
  }
  RawFrame frame;
  frame.opcode = head[0] & 0x0F;
  frame.payload.resize(length);
  if (length > 0 && !readExact(frame.payload.data(), length, deadline)) return std::nullopt;
  return frame;
}

int RawWebSocket::readUntilClose(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return -1;
    const auto frame = read(left);
    if (!frame) return -1;
    if (frame->opcode == 8) return frame->closeCode();
  }
}

}  // namespace tilam::live::test

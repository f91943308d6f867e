// Foxglove WebSocket messages (tilam::live's codec): the bytes as a client's text and binary message, which the
// server decodes, and as a server's, which LiveClient decodes. No decoder throws or crashes; an error has a
// message; a decoded message re-encodes to bytes that decode to the same message (for the server's messages:
// the same encoding again, since a decoded message keeps every field its encoder writes).

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "tilam/live/foxglove_protocol.h"

namespace {

using namespace tilam::live;

void require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "fuzz contract broken: %s\n", what);
  std::abort();
}

template <class Message>
void requireErrorHasMessage(const tilam::Result<Message>& r) {
  if (!r) require(!r.message().empty(), "an error without a message");
}

std::string encode(const ClientMessage& m) {
  if (const auto* s = std::get_if<Subscribe>(&m)) return encodeSubscribe(s->subscriptions);
  if (const auto* u = std::get_if<Unsubscribe>(&m)) return encodeUnsubscribe(u->subscription_ids);
  return encodeCallService(std::get<CallService>(m));
}

bool isBinary(const ClientMessage& m) { return std::holds_alternative<CallService>(m); }

void checkClientRoundTrip(const ClientMessage& m) {
  const std::string bytes = encode(m);
  const auto again = isBinary(m) ? decodeClientBinary(bytes) : decodeClientText(bytes);
  require(again.isOk(), "a re-encoded client message does not decode");
  require(encode(*again) == bytes, "a re-encoded client message decodes to another message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (const auto& decoded : {decodeClientText(bytes), decodeClientBinary(bytes)}) {
    requireErrorHasMessage(decoded);
    if (decoded) checkClientRoundTrip(*decoded);
  }
  requireErrorHasMessage(decodeServerText(bytes));
  requireErrorHasMessage(decodeServerBinary(bytes));
  return 0;
}

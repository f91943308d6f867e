// SICK LMS2xx telegrams (tilam::drivers' protocol layer): the fuzzer's bytes as a serial stream, fed to the
// decoder in pieces whose sizes the first byte picks. The decoder never crashes or reads past its input; every
// telegram it returns has a valid length, re-encodes to bytes that decode to the same telegram, and parses as
// measured values or fails with a message; the bytes it holds never exceed what it was given.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <variant>
#include <vector>

#include "tilam/drivers/lms200/telegram.h"

namespace {

using namespace tilam::lms200;

void require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "fuzz contract broken: %s\n", what);
  std::abort();
}

void check(const Telegram& t) {
  const std::vector<std::uint8_t> bytes = encode(t);
  require(bytes.size() <= kMaxPayload + 6, "a decoded telegram longer than a telegram can be");
  TelegramDecoder again;
  again.feed(bytes);
  const std::optional<Frame> frame = again.next();
  require(frame && std::holds_alternative<Telegram>(*frame), "a re-encoded telegram does not decode");
  require(std::get<Telegram>(*frame) == t, "a re-encoded telegram decodes to another telegram");
  require(!again.next() && again.pending() == 0, "a re-encoded telegram leaves bytes behind");
  const tilam::Result<MeasuredValues> values = parseMeasuredValues(t);
  if (!values) {
    require(!values.message().empty(), "an error without a message");
    return;
  }
  require(values->distances.size() == values->flags.size(), "distances and flags differ in number");
  require(parseMeasuredValues(measuredValuesReply(*values, t.address, t.status))->distances == values->distances,
          "measured values do not round-trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 32;
  TelegramDecoder decoder;
  std::size_t fed = 0;
  for (std::size_t at = 1; at < size; at += piece) {
    const std::size_t n = std::min(piece, size - at);
    decoder.feed(data + at, n);
    fed += n;
    while (std::optional<Frame> frame = decoder.next())
      if (const auto* t = std::get_if<Telegram>(&*frame)) check(*t);
    require(decoder.pending() <= fed, "the decoder holds more bytes than it was given");
  }
  return 0;
}

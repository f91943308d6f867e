#pragma once
// The SICK LMS2xx (LMS200) telegram protocol over RS-232/422 as pure functions over bytes: telegrams are
// encoded and decoded without any port, so that the decoder can be fed arbitrary bytes in a test and every
// telegram of the SICK telegram listing round-trips byte-exactly (tests/data/lms200-telegram-examples).
//
// A telegram is STX (0x02), an address byte, a 16-bit little-endian length, a command byte, its data, a status
// byte in the scanner's replies only, and a CRC-16 over everything before it, low byte first. The length counts
// the bytes between it and the CRC (command, data, status). The host writes to address 0x00; a reply carries
// the scanner's address with bit 7 set (0x80 for the default address). Before a reply the scanner sends one
// byte: ACK (0x06) when it took the command, NAK (0x15) when it did not. docs/devices.md has the commands
// TILAM uses and what each reply means.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/drivers/stream_buffer.h"

namespace tilam::lms200 {

inline constexpr std::uint8_t kStx = 0x02;
inline constexpr std::uint8_t kAck = 0x06;
inline constexpr std::uint8_t kNak = 0x15;
/// The address the host sends to (every scanner on the line listens to it).
inline constexpr std::uint8_t kHostToScanner = 0x00;
/// The bit the scanner sets in the address of its replies.
inline constexpr std::uint8_t kReplyBit = 0x80;
/// The longest telegram the LMS2xx sends or takes: 812 bytes, of which 806 between the length and the CRC.
inline constexpr std::size_t kMaxPayload = 806;

/// The LMS2xx CRC-16 (generator 0x8005, the shift-register algorithm of the telegram listing) of `n` bytes.
std::uint16_t crc16(const std::uint8_t* bytes, std::size_t n);

/// One telegram. A reply (address with kReplyBit) carries a status byte; a host command does not.
struct Telegram {
  std::uint8_t address = kHostToScanner;
  std::uint8_t command = 0;
  std::vector<std::uint8_t> data;
  std::uint8_t status = 0;  ///< replies only
  bool isReply() const { return (address & kReplyBit) != 0; }
  bool operator==(const Telegram& o) const {
    return address == o.address && command == o.command && data == o.data && (!isReply() || status == o.status);
  }
};

/// The bytes of `t` as sent. Throws std::invalid_argument when its payload exceeds kMaxPayload.
std::vector<std::uint8_t> encode(const Telegram& t);

/// What the decoder found in the stream.
struct Ack {};
struct Nak {};
using Frame = std::variant<Telegram, Ack, Nak>;

/// Counters of what the decoder threw away while resynchronising.
struct DecoderCounters {
  std::uint64_t telegrams = 0;      ///< good telegrams
  std::uint64_t crc_errors = 0;     ///< frames whose CRC did not match (their STX skipped, the search goes on)
  std::uint64_t bad_lengths = 0;    ///< an STX followed by a length of 0 or over kMaxPayload
  std::uint64_t skipped_bytes = 0;  ///< bytes outside any frame that were neither ACK nor NAK
};

/// A stream decoder: feed it the bytes as they arrive, in pieces of any size, and take the frames out. Bytes
/// outside a frame other than ACK and NAK are skipped; a frame with a bad length or CRC costs only its STX (the
/// search restarts at the next byte, so a real telegram inside a corrupted one is found), and so does an STX
/// whose length runs past the bytes held when a whole telegram with a good CRC starts after it. It never reads
/// past what it was given and keeps only the bytes it has not parsed.
class TelegramDecoder {
 public:
  void feed(const std::uint8_t* bytes, std::size_t n) { in_.feed(bytes, n); }
  void feed(const std::vector<std::uint8_t>& bytes) { feed(bytes.data(), bytes.size()); }
  /// The next complete frame, or nothing until more bytes come.
  std::optional<Frame> next();
  /// Bytes held that are not yet a complete frame (the start of a telegram).
  std::size_t pending() const { return in_.pending(); }
  /// Forgets the bytes held (after a timeout: what was half-received will not be completed).
  void reset() { in_.clear(); }
  const DecoderCounters& counters() const { return counters_; }

 private:
  bool completeAt(std::size_t at) const;  // a whole telegram with a good CRC starts at in_.bytes[at]
  drivers::StreamBuffer in_;
  DecoderCounters counters_;
};

// --- Commands (host to scanner) and their replies ---------------------------------------------------------

/// Command 0x10: reset and initialise (the scanner replies 0x91 and then sends its power-on message).
Telegram resetCommand();
/// Command 0x31: status request (reply 0xB1).
Telegram statusCommand();
/// Operating modes of command 0x20 (reply 0xA0).
enum class Mode : std::uint8_t {
  MonitorOnRequest = 0x25,     ///< stop continuous output: measured values only on request (0x30)
  ContinuousAllValues = 0x24,  ///< send every scan's values, continuously (0xB0 telegrams)
  Baud38400 = 0x40,
  Baud19200 = 0x41,
  Baud9600 = 0x42,
  Baud500000 = 0x48,
};
Telegram modeCommand(Mode mode);
/// The mode that switches to `baud`; nothing for a rate the LMS200 does not have (9600, 19200, 38400, 500000).
std::optional<Mode> baudMode(int baud);
/// Command 0x30 with 0x01: the measured values of one scan (reply 0xB0).
Telegram requestScanCommand();
/// Command 0x74: the scanner's configuration (reply 0xF4).
Telegram readConfigurationCommand();

/// The fan of a scan: 100 or 180 degrees, at 1, 0.5 or 0.25 degrees (0.25 only with 100 degrees).
struct Variant {
  int angle_deg = 180;
  int resolution_cdeg = 100;  ///< hundredths of a degree: 100, 50 or 25
  /// Beams of a scan: angle / resolution + 1.
  int beams() const { return angle_deg * 100 / resolution_cdeg + 1; }
  /// The angle of beam k in the scanner's frame, degrees: 0..180 for a 180-degree fan, 40..140 for 100 degrees
  /// (the fan is centred on the scanner's forward axis at 90 degrees).
  double beamAngleDeg(int k) const { return (180 - angle_deg) / 2.0 + k * resolution_cdeg / 100.0; }
  bool operator==(const Variant& o) const { return angle_deg == o.angle_deg && resolution_cdeg == o.resolution_cdeg; }
};
/// A variant the LMS200 has, or an error naming what is not.
Status validate(const Variant& v);
/// Command 0x3B (reply 0xBB). Throws std::invalid_argument for a variant validate() refuses.
Telegram variantCommand(const Variant& v);

/// A reply's command byte: the command's with bit 7 set (0x20 -> 0xA0, 0x30 -> 0xB0, 0x3B -> 0xBB).
constexpr std::uint8_t replyTo(std::uint8_t command) { return static_cast<std::uint8_t>(command | 0x80); }

/// Reply 0xA0 to a mode change: true when the scanner took it (data byte 0x00), else an error naming the
/// reason the telegram listing gives (wrong password, other error).
Status parseModeReply(const Telegram& reply);
/// Reply 0xBB to a variant change: the variant the scanner now has, or an error when it refused.
Result<Variant> parseVariantReply(const Telegram& reply);

/// The unit of the distances in a 0xB0 reply.
enum class Unit { Centimetre, Millimetre };

/// One scan's measured values (reply 0xB0 to command 0x30, or each telegram of continuous output).
struct MeasuredValues {
  Unit unit = Unit::Millimetre;
  /// Per beam in fan order: the 13-bit distance in `unit` (values from 8183 are the scanner's error codes:
  /// no return, dazzled, ...), and the three flag bits above it (field A, field B, dazzle).
  std::vector<std::uint16_t> distances;
  std::vector<std::uint8_t> flags;
  /// The distance of beam k in metres, or nothing when the scanner reported no valid return.
  std::optional<double> rangeM(std::size_t k) const;
};
/// Parses reply 0xB0: a 16-bit word (bits 0-9 the number of values, bits 14-15 the unit: 00 cm, 01 mm), then
/// one 16-bit word per value. Errors name the field, e.g. "0xB0 reply: 361 values announced, 120 present".
Result<MeasuredValues> parseMeasuredValues(const Telegram& reply);
/// The reply the scanner at `address` (with kReplyBit) sends for `values`; the emulator's and the tests'.
/// Throws std::invalid_argument for more than 1023 values, a distance over 13 bits or a flag over 3 bits.
Telegram measuredValuesReply(const MeasuredValues& values, std::uint8_t address = kReplyBit,
                             std::uint8_t status = 0x10);

/// "0x20 mode change" etc.: the command's name in the telegram listing, for messages and logs.
std::string commandName(std::uint8_t command);

}  // namespace tilam::lms200

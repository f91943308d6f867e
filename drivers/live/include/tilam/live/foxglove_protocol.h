#pragma once
// The Foxglove WebSocket protocol v1 (subprotocol "foxglove.websocket.v1") as pure functions over bytes: the
// messages TILAM's server sends and the ones its clients send, encoded and decoded without any socket, so that
// the decoders can be fuzzed and every message round-trips in a unit test.
//
// Text messages are JSON objects with an "op" field; binary messages start with a one-byte opcode and carry
// little-endian integers. Supported: serverInfo, status, advertise, unadvertise, advertiseServices,
// serviceCallFailure, Message Data (0x01) and Service Call Response (0x03) from the server; subscribe,
// unsubscribe and Service Call Request (0x02) from the client. The other messages of the spec are recognised
// and refused with an error saying that they are not supported; unknown ones with an error naming them.
//
// Decoders never throw on bad input: they return an Error whose message names the message and the place, e.g.
// "subscribe: subscriptions[2].channelId: expected an unsigned 32-bit integer".

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "tilam/core/result.h"

namespace tilam::live {

/// The WebSocket subprotocol this protocol version is negotiated as.
inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

/// A server-assigned channel id.
using ChannelId = std::uint32_t;
/// A server-assigned service id.
using ServiceId = std::uint32_t;

/// What a channel carries: `encoding` is the message encoding ("protobuf" or "json"), `schema_encoding` the
/// schema's ("protobuf", "jsonschema" or "" to let the client derive it from `encoding`). For protobuf the
/// schema is the binary FileDescriptorSet; the encoder base64-encodes it (the spec's advertise.schema).
struct ChannelSpec {
  std::string topic;
  std::string encoding;
  std::string schema_name;
  std::string schema_encoding;
  std::string schema;
};

/// An advertised channel.
struct Channel {
  ChannelId id = 0;
  ChannelSpec spec;
};

/// One side (request or response) of a service: message encoding, schema name, schema encoding and schema
/// (binary for protobuf; base64-encoded on the wire like a channel's).
struct ServiceMessageSpec {
  std::string encoding;
  std::string schema_name;
  std::string schema_encoding;
  std::string schema;
};

/// What a service is: its name, its type (free text) and the request and response descriptions.
struct ServiceSpec {
  std::string name;
  std::string type;
  ServiceMessageSpec request;
  ServiceMessageSpec response;
};

/// An advertised service.
struct Service {
  ServiceId id = 0;
  ServiceSpec spec;
};

/// The severity of a status message (spec: 0 info, 1 warning, 2 error).
enum class StatusLevel : std::uint8_t { Info = 0, Warning = 1, Error = 2 };

// ---- server -> client -----------------------------------------------------------------------------------------

/// serverInfo: sent first on every connection.
struct ServerInfo {
  std::string name;
  std::vector<std::string> capabilities;         ///< e.g. {"services"}
  std::vector<std::string> supported_encodings;  ///< service call encodings
  std::map<std::string, std::string> metadata;
  std::string session_id;  ///< "" = not sent
};

/// status: a message for the user; `id` "" = not sent.
struct StatusMessage {
  StatusLevel level = StatusLevel::Info;
  std::string message;
  std::string id;
};

/// advertise: new channels.
struct Advertise {
  std::vector<Channel> channels;
};

/// unadvertise: channels gone.
struct Unadvertise {
  std::vector<ChannelId> channel_ids;
};

/// advertiseServices: new services.
struct AdvertiseServices {
  std::vector<Service> services;
};

/// serviceCallFailure: a call that produced no response.
struct ServiceCallFailure {
  ServiceId service_id = 0;
  std::uint32_t call_id = 0;
  std::string message;
};

/// Message Data (binary 0x01): one message of a subscription, its log time in nanoseconds.
struct MessageData {
  std::uint32_t subscription_id = 0;
  std::uint64_t log_time_ns = 0;
  std::string payload;
};

/// Service Call Response (binary 0x03).
struct ServiceCallResponse {
  ServiceId service_id = 0;
  std::uint32_t call_id = 0;
  std::string encoding;
  std::string payload;
};

/// Any message the server sends that this library understands.
using ServerMessage = std::variant<ServerInfo, StatusMessage, Advertise, Unadvertise, AdvertiseServices,
                                   ServiceCallFailure, MessageData, ServiceCallResponse>;

/// JSON text of a serverInfo message.
std::string encodeServerInfo(const ServerInfo& info);
/// JSON text of a status message.
std::string encodeStatus(const StatusMessage& status);
/// JSON text of an advertise message; schemas are base64-encoded.
std::string encodeAdvertise(const std::vector<Channel>& channels);
/// JSON text of an unadvertise message.
std::string encodeUnadvertise(const std::vector<ChannelId>& channel_ids);
/// JSON text of an advertiseServices message. Each service carries both the current `request`/`response`
/// objects and the older `requestSchema`/`responseSchema` strings, so that old and new clients understand it.
std::string encodeAdvertiseServices(const std::vector<Service>& services);
/// JSON text of a serviceCallFailure message.
std::string encodeServiceCallFailure(const ServiceCallFailure& failure);
/// Binary Message Data: 0x01, subscription id (u32 LE), log time (u64 LE, ns), payload.
std::string encodeMessageData(std::uint32_t subscription_id, std::uint64_t log_time_ns, std::string_view payload);
/// Binary Service Call Response: 0x03, service id, call id, encoding length (u32 LE each), encoding, payload.
std::string encodeServiceCallResponse(ServiceId service_id, std::uint32_t call_id, std::string_view encoding,
                                      std::string_view payload);

/// Decodes a text message from the server.
Result<ServerMessage> decodeServerText(std::string_view text);
/// Decodes a binary message from the server.
Result<ServerMessage> decodeServerBinary(std::string_view bytes);

// ---- client -> server -----------------------------------------------------------------------------------------

/// One subscription: the client's id for it and the channel.
struct Subscription {
  std::uint32_t id = 0;
  ChannelId channel_id = 0;
};

/// subscribe.
struct Subscribe {
  std::vector<Subscription> subscriptions;
};

/// unsubscribe.
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};

/// Service Call Request (binary 0x02).
struct CallService {
  ServiceId service_id = 0;
  std::uint32_t call_id = 0;
  std::string encoding;
  std::string payload;
};

/// Any message a client sends that this library's server supports.
using ClientMessage = std::variant<Subscribe, Unsubscribe, CallService>;

/// JSON text of a subscribe message.
std::string encodeSubscribe(const std::vector<Subscription>& subscriptions);
/// JSON text of an unsubscribe message.
std::string encodeUnsubscribe(const std::vector<std::uint32_t>& subscription_ids);
/// Binary Service Call Request: 0x02, service id, call id, encoding length (u32 LE each), encoding, payload.
std::string encodeCallService(const CallService& call);

/// Decodes a text message from a client.
Result<ClientMessage> decodeClientText(std::string_view text);
/// Decodes a binary message from a client.
Result<ClientMessage> decodeClientBinary(std::string_view bytes);

// ---- base64 (RFC 4648 section 4, with padding) ----------------------------------------------------------------

/// The standard base64 alphabet, padded with '='.
std::string base64Encode(std::string_view bytes);
/// Decodes padded standard base64; refuses characters outside the alphabet, wrong padding or a length that is
/// not a multiple of 4, naming the offset.
Result<std::string> base64Decode(std::string_view text);

}  // namespace tilam::live

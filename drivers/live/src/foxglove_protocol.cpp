// The Foxglove WebSocket protocol v1, message by message as its spec (docs/spec.md of the ws-protocol
// repository, "JSON messages" and "Binary messages") lays them out.
#include "tilam/live/foxglove_protocol.h"

#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

namespace tilam::live {
namespace {

using nlohmann::json;

// Text that may hold bytes from a peer (status messages quoting a client's op) must not make dump() throw on
// invalid UTF-8: such bytes become U+FFFD.
std::string dumpJson(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// ---- little-endian bytes (spec: "All integer types ... are encoded with little-endian byte order") ----

void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += char((v >> (8 * i)) & 0xFF);
}
void putU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out += char((v >> (8 * i)) & 0xFF);
}

// Reads the binary layout of one message front to back; every read names the field on failure.
class ByteReader {
 public:
  ByteReader(std::string_view bytes, std::string message) : bytes_(bytes), message_(std::move(message)) {}

  Result<std::uint32_t> u32(const char* field) {
    if (bytes_.size() - pos_ < 4) return truncated(field, 4);
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    pos_ += 4;
    return v;
  }
  Result<std::uint64_t> u64(const char* field) {
    if (bytes_.size() - pos_ < 8) return truncated(field, 8);
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t(static_cast<unsigned char>(bytes_[pos_ + i])) << (8 * i);
    pos_ += 8;
    return v;
  }
  Result<std::string> bytes(const char* field, std::uint32_t n) {
    if (bytes_.size() - pos_ < n) return truncated(field, n);
    std::string v(bytes_.substr(pos_, n));
    pos_ += n;
    return v;
  }
  std::string rest() {
    std::string v(bytes_.substr(pos_));
    pos_ = bytes_.size();
    return v;
  }

 private:
  Error truncated(const char* field, std::size_t n) const {
    return Error(message_ + ": " + field + " at byte " + std::to_string(pos_) + ": expected " + std::to_string(n) +
                 " bytes, only " + std::to_string(bytes_.size() - pos_) + " left");
  }

  std::string_view bytes_;
  std::string message_;
  std::size_t pos_ = 1;  // after the opcode
};

// `lhs = value of expr`, or return its error.
#define TILAM_LIVE_CONCAT_(a, b) a##b
#define TILAM_LIVE_CONCAT(a, b) TILAM_LIVE_CONCAT_(a, b)
#define TILAM_ASSIGN_OR_RETURN_(tmp, lhs, expr) \
  auto tmp = (expr);                            \
  if (!tmp) return tmp.error();                 \
  lhs = std::move(tmp).value()
#define TILAM_ASSIGN_OR_RETURN(lhs, expr) TILAM_ASSIGN_OR_RETURN_(TILAM_LIVE_CONCAT(assigned_, __LINE__), lhs, expr)

std::string hexByte(unsigned char b) {
  static constexpr char kHex[] = "0123456789abcdef";
  return std::string("0x") + kHex[b >> 4] + kHex[b & 15];
}

// ---- JSON access with the place in the message named ----

// Places read "op: field[i].member": the first step after the op name gets ": ", later ones ".".
std::string join(const std::string& place, const std::string& key) {
  return place.find(':') == std::string::npos ? place + ": " + key : place + "." + key;
}

const char* typeName(const json& j) {
  if (j.is_number_unsigned() || j.is_number_integer()) return "an integer";
  return j.type_name();
}

Result<json> parseObject(std::string_view text) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    // e.byte counts from 1 (the character it stopped at); offsets here count from 0.
    return Error("invalid JSON at byte " + std::to_string(e.byte == 0 ? 0 : e.byte - 1) + " of " +
                 std::to_string(text.size()));
  } catch (const json::out_of_range&) {
    return Error("invalid JSON: a number out of range (beyond a double)");
  } catch (const json::exception&) {
    return Error("invalid JSON");
  }
  if (!j.is_object()) return Error(std::string("expected a JSON object, found ") + typeName(j));
  return j;
}

Result<std::string> opOf(const json& j) {
  const auto it = j.find("op");
  if (it == j.end()) return Error("missing field 'op'");
  if (!it->is_string()) return Error(std::string("op: expected a string, found ") + typeName(*it));
  return it->get<std::string>();
}

Error expected(const std::string& place, const char* what, const json& found) {
  return Error(place + ": expected " + what + ", found " + typeName(found));
}

Result<const json*> field(const json& obj, const std::string& place, const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) return Error(join(place, key) + ": missing");
  return &*it;
}

Result<std::uint32_t> asU32(const json& j, const std::string& place) {
  if (j.is_number_unsigned() && j.get<std::uint64_t>() <= std::numeric_limits<std::uint32_t>::max()) {
    return static_cast<std::uint32_t>(j.get<std::uint64_t>());
  }
  return expected(place, "an unsigned 32-bit integer", j);
}

Result<std::string> asString(const json& j, const std::string& place) {
  if (!j.is_string()) return expected(place, "a string", j);
  return j.get<std::string>();
}

Result<std::uint32_t> u32Field(const json& obj, const std::string& place, const char* key) {
  TILAM_ASSIGN_OR_RETURN(const json* v, field(obj, place, key));
  return asU32(*v, join(place, key));
}

Result<std::string> stringField(const json& obj, const std::string& place, const char* key) {
  TILAM_ASSIGN_OR_RETURN(const json* v, field(obj, place, key));
  return asString(*v, join(place, key));
}

// An optional string field: "" when absent.
Result<std::string> optionalStringField(const json& obj, const std::string& place, const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return std::string();
  return asString(*it, join(place, key));
}

Result<const json*> arrayField(const json& obj, const std::string& place, const char* key) {
  TILAM_ASSIGN_OR_RETURN(const json* v, field(obj, place, key));
  if (!v->is_array()) return expected(join(place, key), "an array", *v);
  return v;
}

Result<std::vector<std::uint32_t>> u32ArrayField(const json& obj, const std::string& op, const char* key) {
  TILAM_ASSIGN_OR_RETURN(const json* array, arrayField(obj, op, key));
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < array->size(); ++i) {
    TILAM_ASSIGN_OR_RETURN(const std::uint32_t v, asU32((*array)[i], join(op, key) + "[" + std::to_string(i) + "]"));
    out.push_back(v);
  }
  return out;
}

// Protobuf schemas travel base64-encoded (spec, Advertise: "schema: string"; binary FileDescriptorSets cannot be
// JSON strings); others as they are.
std::string schemaOnWire(const std::string& encoding, const std::string& schema_encoding, const std::string& schema) {
  const std::string& effective = schema_encoding.empty() ? encoding : schema_encoding;
  return effective == "protobuf" ? base64Encode(schema) : schema;
}

Result<std::string> schemaFromWire(const std::string& encoding, const std::string& schema_encoding,
                                   const std::string& wire, const std::string& place) {
  const std::string& effective = schema_encoding.empty() ? encoding : schema_encoding;
  if (effective != "protobuf") return wire;
  auto decoded = base64Decode(wire);
  if (!decoded) return decoded.error().withContext(place);
  return decoded;
}

// The messages of the spec this library recognises but does not implement, by direction.
bool isUnsupportedClientOp(const std::string& op) {
  for (const char* known :
       {"advertise", "unadvertise", "getParameters", "setParameters", "subscribeParameterUpdates",
        "unsubscribeParameterUpdates", "subscribeConnectionGraph", "unsubscribeConnectionGraph", "fetchAsset"}) {
    if (op == known) return true;
  }
  return false;
}

bool isUnsupportedServerOp(const std::string& op) {
  for (const char* known : {"removeStatus", "parameterValues", "unadvertiseServices", "connectionGraphUpdate"}) {
    if (op == known) return true;
  }
  return false;
}

// ---- server messages ----

Result<ServerMessage> decodeServerInfo(const json& j) {
  const std::string op = "serverInfo";
  ServerInfo info;
  TILAM_ASSIGN_OR_RETURN(info.name, stringField(j, op, "name"));
  TILAM_ASSIGN_OR_RETURN(const json* caps, arrayField(j, op, "capabilities"));
  for (std::size_t i = 0; i < caps->size(); ++i) {
    TILAM_ASSIGN_OR_RETURN(std::string c,
                           asString((*caps)[i], join(op, "capabilities") + "[" + std::to_string(i) + "]"));
    info.capabilities.push_back(std::move(c));
  }
  if (const auto it = j.find("supportedEncodings"); it != j.end()) {
    if (!it->is_array()) return expected(join(op, "supportedEncodings"), "an array", *it);
    for (std::size_t i = 0; i < it->size(); ++i) {
      TILAM_ASSIGN_OR_RETURN(std::string e,
                             asString((*it)[i], join(op, "supportedEncodings") + "[" + std::to_string(i) + "]"));
      info.supported_encodings.push_back(std::move(e));
    }
  }
  if (const auto it = j.find("metadata"); it != j.end()) {
    if (!it->is_object()) return expected(join(op, "metadata"), "an object", *it);
    for (const auto& [key, value] : it->items()) {
      TILAM_ASSIGN_OR_RETURN(std::string v, asString(value, join(join(op, "metadata"), key)));
      info.metadata[key] = std::move(v);
    }
  }
  TILAM_ASSIGN_OR_RETURN(info.session_id, optionalStringField(j, op, "sessionId"));
  return ServerMessage(std::move(info));
}

Result<ServerMessage> decodeStatus(const json& j) {
  const std::string op = "status";
  StatusMessage status;
  TILAM_ASSIGN_OR_RETURN(const std::uint32_t level, u32Field(j, op, "level"));
  if (level > 2) return Error(op + ": level: expected 0, 1 or 2, found " + std::to_string(level));
  status.level = static_cast<StatusLevel>(level);
  TILAM_ASSIGN_OR_RETURN(status.message, stringField(j, op, "message"));
  TILAM_ASSIGN_OR_RETURN(status.id, optionalStringField(j, op, "id"));
  return ServerMessage(std::move(status));
}

Result<ServerMessage> decodeAdvertise(const json& j) {
  const std::string op = "advertise";
  TILAM_ASSIGN_OR_RETURN(const json* array, arrayField(j, op, "channels"));
  Advertise advertise;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string place = join(op, "channels") + "[" + std::to_string(i) + "]";
    const json& c = (*array)[i];
    if (!c.is_object()) return expected(place, "an object", c);
    Channel channel;
    TILAM_ASSIGN_OR_RETURN(channel.id, u32Field(c, place, "id"));
    TILAM_ASSIGN_OR_RETURN(channel.spec.topic, stringField(c, place, "topic"));
    TILAM_ASSIGN_OR_RETURN(channel.spec.encoding, stringField(c, place, "encoding"));
    TILAM_ASSIGN_OR_RETURN(channel.spec.schema_name, stringField(c, place, "schemaName"));
    TILAM_ASSIGN_OR_RETURN(channel.spec.schema_encoding, optionalStringField(c, place, "schemaEncoding"));
    TILAM_ASSIGN_OR_RETURN(const std::string wire, stringField(c, place, "schema"));
    TILAM_ASSIGN_OR_RETURN(channel.spec.schema, schemaFromWire(channel.spec.encoding, channel.spec.schema_encoding,
                                                               wire, join(place, "schema")));
    advertise.channels.push_back(std::move(channel));
  }
  return ServerMessage(std::move(advertise));
}

Result<ServiceMessageSpec> decodeServiceMessage(const json& s, const std::string& place, const char* side) {
  ServiceMessageSpec spec;
  const std::string side_place = join(place, side);
  const auto it = s.find(side);
  if (it != s.end()) {
    if (!it->is_object()) return expected(side_place, "an object", *it);
    TILAM_ASSIGN_OR_RETURN(spec.encoding, stringField(*it, side_place, "encoding"));
    TILAM_ASSIGN_OR_RETURN(spec.schema_name, stringField(*it, side_place, "schemaName"));
    TILAM_ASSIGN_OR_RETURN(spec.schema_encoding, stringField(*it, side_place, "schemaEncoding"));
    TILAM_ASSIGN_OR_RETURN(const std::string wire, stringField(*it, side_place, "schema"));
    TILAM_ASSIGN_OR_RETURN(spec.schema,
                           schemaFromWire(spec.encoding, spec.schema_encoding, wire, join(side_place, "schema")));
    return spec;
  }
  // The older form: only a schema string (spec: "requestSchema ... Required if request is not given").
  const std::string legacy = std::string(side) + "Schema";
  if (s.find(legacy) == s.end()) return Error(place + ": missing both '" + side + "' and '" + legacy + "'");
  TILAM_ASSIGN_OR_RETURN(spec.schema, stringField(s, place, legacy.c_str()));
  return spec;
}

Result<ServerMessage> decodeAdvertiseServices(const json& j) {
  const std::string op = "advertiseServices";
  TILAM_ASSIGN_OR_RETURN(const json* array, arrayField(j, op, "services"));
  AdvertiseServices advertise;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const std::string place = join(op, "services") + "[" + std::to_string(i) + "]";
    const json& s = (*array)[i];
    if (!s.is_object()) return expected(place, "an object", s);
    Service service;
    TILAM_ASSIGN_OR_RETURN(service.id, u32Field(s, place, "id"));
    TILAM_ASSIGN_OR_RETURN(service.spec.name, stringField(s, place, "name"));
    TILAM_ASSIGN_OR_RETURN(service.spec.type, stringField(s, place, "type"));
    TILAM_ASSIGN_OR_RETURN(service.spec.request, decodeServiceMessage(s, place, "request"));
    TILAM_ASSIGN_OR_RETURN(service.spec.response, decodeServiceMessage(s, place, "response"));
    advertise.services.push_back(std::move(service));
  }
  return ServerMessage(std::move(advertise));
}

Result<ServerMessage> decodeServiceCallFailure(const json& j) {
  const std::string op = "serviceCallFailure";
  ServiceCallFailure failure;
  TILAM_ASSIGN_OR_RETURN(failure.service_id, u32Field(j, op, "serviceId"));
  TILAM_ASSIGN_OR_RETURN(failure.call_id, u32Field(j, op, "callId"));
  TILAM_ASSIGN_OR_RETURN(failure.message, stringField(j, op, "message"));
  return ServerMessage(std::move(failure));
}

json serviceMessageJson(const ServiceMessageSpec& m) {
  return {{"encoding", m.encoding},
          {"schemaName", m.schema_name},
          {"schemaEncoding", m.schema_encoding},
          {"schema", schemaOnWire(m.encoding, m.schema_encoding, m.schema)}};
}

}  // namespace

// ---- server -> client encoders ----

std::string encodeServerInfo(const ServerInfo& info) {
  json j = {{"op", "serverInfo"},
            {"name", info.name},
            {"capabilities", info.capabilities},
            {"supportedEncodings", info.supported_encodings},
            {"metadata", info.metadata}};
  if (!info.session_id.empty()) j["sessionId"] = info.session_id;
  return dumpJson(j);
}

std::string encodeStatus(const StatusMessage& status) {
  json j = {{"op", "status"}, {"level", static_cast<int>(status.level)}, {"message", status.message}};
  if (!status.id.empty()) j["id"] = status.id;
  return dumpJson(j);
}

std::string encodeAdvertise(const std::vector<Channel>& channels) {
  json array = json::array();
  for (const Channel& c : channels) {
    json channel = {{"id", c.id},
                    {"topic", c.spec.topic},
                    {"encoding", c.spec.encoding},
                    {"schemaName", c.spec.schema_name},
                    {"schema", schemaOnWire(c.spec.encoding, c.spec.schema_encoding, c.spec.schema)}};
    if (!c.spec.schema_encoding.empty()) channel["schemaEncoding"] = c.spec.schema_encoding;
    array.push_back(std::move(channel));
  }
  return dumpJson({{"op", "advertise"}, {"channels", std::move(array)}});
}

std::string encodeUnadvertise(const std::vector<ChannelId>& channel_ids) {
  return dumpJson({{"op", "unadvertise"}, {"channelIds", channel_ids}});
}

std::string encodeAdvertiseServices(const std::vector<Service>& services) {
  json array = json::array();
  for (const Service& s : services) {
    array.push_back({{"id", s.id},
                     {"name", s.spec.name},
                     {"type", s.spec.type},
                     {"request", serviceMessageJson(s.spec.request)},
                     {"response", serviceMessageJson(s.spec.response)},
                     {"requestSchema",
                      schemaOnWire(s.spec.request.encoding, s.spec.request.schema_encoding, s.spec.request.schema)},
                     {"responseSchema", schemaOnWire(s.spec.response.encoding, s.spec.response.schema_encoding,
                                                     s.spec.response.schema)}});
  }
  return dumpJson({{"op", "advertiseServices"}, {"services", std::move(array)}});
}

std::string encodeServiceCallFailure(const ServiceCallFailure& failure) {
  return dumpJson({{"op", "serviceCallFailure"},
                   {"serviceId", failure.service_id},
                   {"callId", failure.call_id},
                   {"message", failure.message}});
}

std::string encodeMessageData(std::uint32_t subscription_id, std::uint64_t log_time_ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out += char(0x01);
  putU32(out, subscription_id);
  putU64(out, log_time_ns);
  out.append(payload);
  return out;
}

std::string encodeServiceCallResponse(ServiceId service_id, std::uint32_t call_id, std::string_view encoding,
                                      std::string_view payload) {
  std::string out;
  out.reserve(13 + encoding.size() + payload.size());
  out += char(0x03);
  putU32(out, service_id);
  putU32(out, call_id);
  putU32(out, static_cast<std::uint32_t>(encoding.size()));
  out.append(encoding);
  out.append(payload);
  return out;
}

// ---- server -> client decoders ----

Result<ServerMessage> decodeServerText(std::string_view text) {
  TILAM_ASSIGN_OR_RETURN(const json j, parseObject(text));
  TILAM_ASSIGN_OR_RETURN(const std::string op, opOf(j));
  if (op == "serverInfo") return decodeServerInfo(j);
  if (op == "status") return decodeStatus(j);
  if (op == "advertise") return decodeAdvertise(j);
  if (op == "unadvertise") {
    Unadvertise unadvertise;
    TILAM_ASSIGN_OR_RETURN(unadvertise.channel_ids, u32ArrayField(j, op, "channelIds"));
    return ServerMessage(std::move(unadvertise));
  }
  if (op == "advertiseServices") return decodeAdvertiseServices(j);
  if (op == "serviceCallFailure") return decodeServiceCallFailure(j);
  if (isUnsupportedServerOp(op)) return Error("op '" + op + "' is not supported by this client");
  return Error("unknown op '" + op + "'");
}

Result<ServerMessage> decodeServerBinary(std::string_view bytes) {
  if (bytes.empty()) return Error("empty binary message (expected an opcode byte)");
  const auto opcode = static_cast<unsigned char>(bytes[0]);
  if (opcode == 0x01) {
    ByteReader reader(bytes, "message data");
    MessageData data;
    TILAM_ASSIGN_OR_RETURN(data.subscription_id, reader.u32("subscription id"));
    TILAM_ASSIGN_OR_RETURN(data.log_time_ns, reader.u64("log time"));
    data.payload = reader.rest();
    return ServerMessage(std::move(data));
  }
  if (opcode == 0x03) {
    ByteReader reader(bytes, "service call response");
    ServiceCallResponse response;
    TILAM_ASSIGN_OR_RETURN(response.service_id, reader.u32("service id"));
    TILAM_ASSIGN_OR_RETURN(response.call_id, reader.u32("call id"));
    TILAM_ASSIGN_OR_RETURN(const std::uint32_t length, reader.u32("encoding length"));
    TILAM_ASSIGN_OR_RETURN(response.encoding, reader.bytes("encoding", length));
    response.payload = reader.rest();
    return ServerMessage(std::move(response));
  }
  if (opcode == 0x02 || opcode == 0x04) {
    return Error("binary opcode " + hexByte(opcode) + (opcode == 0x02 ? " (time)" : " (fetch asset response)") +
                 " is not supported by this client");
  }
  return Error("unknown binary opcode " + hexByte(opcode));
}

// ---- client -> server encoders ----

std::string encodeSubscribe(const std::vector<Subscription>& subscriptions) {
  json array = json::array();
  for (const Subscription& s : subscriptions) array.push_back({{"id", s.id}, {"channelId", s.channel_id}});
  return dumpJson({{"op", "subscribe"}, {"subscriptions", std::move(array)}});
}

std::string encodeUnsubscribe(const std::vector<std::uint32_t>& subscription_ids) {
  return dumpJson({{"op", "unsubscribe"}, {"subscriptionIds", subscription_ids}});
}

std::string encodeCallService(const CallService& call) {
  std::string out = encodeServiceCallResponse(call.service_id, call.call_id, call.encoding, call.payload);
  out[0] = char(0x02);  // the same layout as the response (spec, Service Call Request)
  return out;
}

// ---- client -> server decoders ----

Result<ClientMessage> decodeClientText(std::string_view text) {
  TILAM_ASSIGN_OR_RETURN(const json j, parseObject(text));
  TILAM_ASSIGN_OR_RETURN(const std::string op, opOf(j));
  if (op == "subscribe") {
    TILAM_ASSIGN_OR_RETURN(const json* array, arrayField(j, op, "subscriptions"));
    Subscribe subscribe;
    for (std::size_t i = 0; i < array->size(); ++i) {
      const std::string place = join(op, "subscriptions") + "[" + std::to_string(i) + "]";
      const json& s = (*array)[i];
      if (!s.is_object()) return expected(place, "an object", s);
      Subscription sub;
      TILAM_ASSIGN_OR_RETURN(sub.id, u32Field(s, place, "id"));
      TILAM_ASSIGN_OR_RETURN(sub.channel_id, u32Field(s, place, "channelId"));
      subscribe.subscriptions.push_back(sub);
    }
    return ClientMessage(std::move(subscribe));
  }
  if (op == "unsubscribe") {
    Unsubscribe unsubscribe;
    TILAM_ASSIGN_OR_RETURN(unsubscribe.subscription_ids, u32ArrayField(j, op, "subscriptionIds"));
    return ClientMessage(std::move(unsubscribe));
  }
  if (isUnsupportedClientOp(op)) return Error("op '" + op + "' is not supported by this server");
  return Error("unknown op '" + op + "'");
}

Result<ClientMessage> decodeClientBinary(std::string_view bytes) {
  if (bytes.empty()) return Error("empty binary message (expected an opcode byte)");
  const auto opcode = static_cast<unsigned char>(bytes[0]);
  if (opcode == 0x02) {
    ByteReader reader(bytes, "service call request");
    CallService call;
    TILAM_ASSIGN_OR_RETURN(call.service_id, reader.u32("service id"));
    TILAM_ASSIGN_OR_RETURN(call.call_id, reader.u32("call id"));
    TILAM_ASSIGN_OR_RETURN(const std::uint32_t length, reader.u32("encoding length"));
    TILAM_ASSIGN_OR_RETURN(call.encoding, reader.bytes("encoding", length));
    call.payload = reader.rest();
    return ClientMessage(std::move(call));
  }
  if (opcode == 0x01) return Error("binary opcode 0x01 (client message data) is not supported by this server");
  return Error("unknown binary opcode " + hexByte(opcode));
}

}  // namespace tilam::live

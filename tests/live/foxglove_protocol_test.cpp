// The protocol codec: every message round-trips through its encoder and decoder, the JSON has the spec's field
// names (checked with an independent JSON parser), the binary layouts are the spec's bytes, and every decoder
// names the place of malformed input.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "tilam/live/foxglove_protocol.h"

namespace tilam::live {
namespace {

using nlohmann::json;

template <class T, class V>
T as(const Result<V>& r) {
  EXPECT_TRUE(r) << (r ? "" : r.message());
  EXPECT_TRUE(std::holds_alternative<T>(*r));
  return std::get<T>(*r);
}

const std::string kBinarySchema("\x0a\x05\x00\xff\x10proto", 11);

TEST(FoxgloveProtocol, ServerInfoRoundTripsWithSpecFieldNames) {
  ServerInfo info{"tilam-robot", {"services"}, {"protobuf", "json"}, {{"robot", "r1"}}, "1675789422160"};
  const std::string text = encodeServerInfo(info);
  const json j = json::parse(text);
  EXPECT_EQ(j["op"], "serverInfo");
  EXPECT_EQ(j["capabilities"], json::array({"services"}));
  EXPECT_EQ(j["supportedEncodings"], json::array({"protobuf", "json"}));
  EXPECT_EQ(j["metadata"]["robot"], "r1");
  EXPECT_EQ(j["sessionId"], "1675789422160");
  const auto back = as<ServerInfo>(decodeServerText(text));
  EXPECT_EQ(back.name, info.name);
  EXPECT_EQ(back.capabilities, info.capabilities);
  EXPECT_EQ(back.supported_encodings, info.supported_encodings);
  EXPECT_EQ(back.metadata, info.metadata);
  EXPECT_EQ(back.session_id, info.session_id);
}

TEST(FoxgloveProtocol, StatusRoundTrips) {
  const std::string text = encodeStatus({StatusLevel::Warning, "low battery", "battery"});
  const json j = json::parse(text);
  EXPECT_EQ(j["level"], 1);
  EXPECT_EQ(j["id"], "battery");
  const auto back = as<StatusMessage>(decodeServerText(text));
  EXPECT_EQ(back.level, StatusLevel::Warning);
  EXPECT_EQ(back.message, "low battery");
  EXPECT_EQ(back.id, "battery");
  EXPECT_FALSE(json::parse(encodeStatus({StatusLevel::Info, "x", ""})).contains("id"));
}

TEST(FoxgloveProtocol, StatusWithInvalidUtf8IsStillJson) {
  const std::string text = encodeStatus({StatusLevel::Error, "unknown op '\xff'", ""});
  EXPECT_TRUE(json::accept(text));
}

TEST(FoxgloveProtocol, AdvertiseBase64EncodesProtobufSchemasOnly) {
  const std::vector<Channel> channels{{3, {"/pose", "protobuf", "foxglove.PoseInFrame", "protobuf", kBinarySchema}},
                                      {4, {"/stats", "json", "Stats", "jsonschema", R"({"type":"object"})"}},
                                      {5, {"/legacy", "protobuf", "X", "", kBinarySchema}}};
  const std::string text = encodeAdvertise(channels);
  const json j = json::parse(text);
  EXPECT_EQ(j["op"], "advertise");
  EXPECT_EQ(j["channels"][0]["id"], 3);
  EXPECT_EQ(j["channels"][0]["topic"], "/pose");
  EXPECT_EQ(j["channels"][0]["schemaName"], "foxglove.PoseInFrame");
  EXPECT_EQ(j["channels"][0]["schemaEncoding"], "protobuf");
  EXPECT_EQ(j["channels"][0]["schema"], base64Encode(kBinarySchema));
  EXPECT_EQ(j["channels"][1]["schema"], R"({"type":"object"})");
  EXPECT_FALSE(j["channels"][2].contains("schemaEncoding"));
  EXPECT_EQ(j["channels"][2]["schema"], base64Encode(kBinarySchema));
  const auto back = as<Advertise>(decodeServerText(text));
  ASSERT_EQ(back.channels.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back.channels[i].id, channels[i].id);
    EXPECT_EQ(back.channels[i].spec.topic, channels[i].spec.topic);
    EXPECT_EQ(back.channels[i].spec.encoding, channels[i].spec.encoding);
    EXPECT_EQ(back.channels[i].spec.schema_name, channels[i].spec.schema_name);
    EXPECT_EQ(back.channels[i].spec.schema_encoding, channels[i].spec.schema_encoding);
    EXPECT_EQ(back.channels[i].spec.schema, channels[i].spec.schema);
  }
}

TEST(FoxgloveProtocol, UnadvertiseRoundTrips) {
  const std::string text = encodeUnadvertise({1, 2, 4294967295u});
  EXPECT_EQ(json::parse(text)["channelIds"], json::array({1, 2, 4294967295u}));
  EXPECT_EQ(as<Unadvertise>(decodeServerText(text)).channel_ids, (std::vector<ChannelId>{1, 2, 4294967295u}));
}

TEST(FoxgloveProtocol, AdvertiseServicesSendsCurrentAndLegacyFields) {
  const ServiceSpec spec{"/set_mode",
                         "tilam.SetMode",
                         {"json", "SetModeRequest", "jsonschema", R"({"type":"object"})"},
                         {"protobuf", "SetModeResponse", "protobuf", kBinarySchema}};
  const std::string text = encodeAdvertiseServices({{7, spec}});
  const json s = json::parse(text)["services"][0];
  EXPECT_EQ(s["id"], 7);
  EXPECT_EQ(s["name"], "/set_mode");
  EXPECT_EQ(s["type"], "tilam.SetMode");
  EXPECT_EQ(s["request"]["encoding"], "json");
  EXPECT_EQ(s["request"]["schemaName"], "SetModeRequest");
  EXPECT_EQ(s["request"]["schemaEncoding"], "jsonschema");
  EXPECT_EQ(s["request"]["schema"], R"({"type":"object"})");
  EXPECT_EQ(s["response"]["schema"], base64Encode(kBinarySchema));
  EXPECT_EQ(s["requestSchema"], R"({"type":"object"})");
  EXPECT_EQ(s["responseSchema"], base64Encode(kBinarySchema));
  const auto back = as<AdvertiseServices>(decodeServerText(text));
  ASSERT_EQ(back.services.size(), 1u);
  EXPECT_EQ(back.services[0].id, 7u);
  EXPECT_EQ(back.services[0].spec.type, spec.type);
  EXPECT_EQ(back.services[0].spec.request.schema_name, "SetModeRequest");
  EXPECT_EQ(back.services[0].spec.response.encoding, "protobuf");
  EXPECT_EQ(back.services[0].spec.response.schema, kBinarySchema);
}

TEST(FoxgloveProtocol, AdvertiseServicesAcceptsTheLegacyFormAlone) {
  const auto back = as<AdvertiseServices>(
      decodeServerText(R"({"op":"advertiseServices","services":[{"id":1,"name":"foo","type":"std_srvs/Empty",)"
                       R"("requestSchema":"","responseSchema":"bool ok"}]})"));
  ASSERT_EQ(back.services.size(), 1u);
  EXPECT_EQ(back.services[0].spec.response.schema, "bool ok");
}

TEST(FoxgloveProtocol, ServiceCallFailureRoundTrips) {
  const auto back = as<ServiceCallFailure>(decodeServerText(encodeServiceCallFailure({2, 9, "no such mode"})));
  EXPECT_EQ(back.service_id, 2u);
  EXPECT_EQ(back.call_id, 9u);
  EXPECT_EQ(back.message, "no such mode");
}

TEST(FoxgloveProtocol, MessageDataHasTheSpecLayout) {
  const std::string bytes = encodeMessageData(0x04030201u, 0x0c0b0a0908070605ull, std::string("ab\0c", 4));
  EXPECT_EQ(bytes, std::string("\x01\x01\x02\x03\x04\x05\x06\x07\x08\x09\x0a\x0b\x0c"
                               "ab\0c",
                               17));
  const auto back = as<MessageData>(decodeServerBinary(bytes));
  EXPECT_EQ(back.subscription_id, 0x04030201u);
  EXPECT_EQ(back.log_time_ns, 0x0c0b0a0908070605ull);
  EXPECT_EQ(back.payload, std::string("ab\0c", 4));
}

TEST(FoxgloveProtocol, ServiceCallResponseAndRequestHaveTheSpecLayout) {
  const std::string response = encodeServiceCallResponse(1, 2, "json", "{}");
  EXPECT_EQ(response, std::string("\x03\x01\0\0\0\x02\0\0\0\x04\0\0\0json{}", 19));
  const auto r = as<ServiceCallResponse>(decodeServerBinary(response));
  EXPECT_EQ(r.service_id, 1u);
  EXPECT_EQ(r.call_id, 2u);
  EXPECT_EQ(r.encoding, "json");
  EXPECT_EQ(r.payload, "{}");

  const std::string request = encodeCallService({5, 6, "protobuf", kBinarySchema});
  EXPECT_EQ(request[0], '\x02');
  const auto c = as<CallService>(decodeClientBinary(request));
  EXPECT_EQ(c.service_id, 5u);
  EXPECT_EQ(c.call_id, 6u);
  EXPECT_EQ(c.encoding, "protobuf");
  EXPECT_EQ(c.payload, kBinarySchema);
}

TEST(FoxgloveProtocol, SubscribeAndUnsubscribeRoundTrip) {
  const std::string text = encodeSubscribe({{0, 3}, {1, 5}});
  const json j = json::parse(text);
  EXPECT_EQ(j["subscriptions"][1]["id"], 1);
  EXPECT_EQ(j["subscriptions"][1]["channelId"], 5);
  const auto s = as<Subscribe>(decodeClientText(text));
  ASSERT_EQ(s.subscriptions.size(), 2u);
  EXPECT_EQ(s.subscriptions[1].id, 1u);
  EXPECT_EQ(s.subscriptions[1].channel_id, 5u);
  EXPECT_EQ(as<Unsubscribe>(decodeClientText(encodeUnsubscribe({0, 1}))).subscription_ids,
            (std::vector<std::uint32_t>{0, 1}));
}

TEST(FoxgloveProtocol, DecodesTheSpecsOwnSubscribeExample) {
  const auto s = as<Subscribe>(decodeClientText(
      R"({ "op": "subscribe", "subscriptions": [ { "id": 0, "channelId": 3 }, { "id": 1, "channelId": 5 } ] })"));
  EXPECT_EQ(s.subscriptions.size(), 2u);
}

std::string clientError(std::string_view text) {
  const auto r = decodeClientText(text);
  return r ? "ok" : r.message();
}
std::string clientBinaryError(std::string_view bytes) {
  const auto r = decodeClientBinary(bytes);
  return r ? "ok" : r.message();
}
std::string serverError(std::string_view text) {
  const auto r = decodeServerText(text);
  return r ? "ok" : r.message();
}
std::string serverBinaryError(std::string_view bytes) {
  const auto r = decodeServerBinary(bytes);
  return r ? "ok" : r.message();
}

TEST(FoxgloveProtocol, ClientTextErrorsNameThePlace) {
  EXPECT_EQ(clientError("{\"op\":"), "invalid JSON at byte 6 of 6");
  EXPECT_EQ(clientError(R"({"op":1e400})"), "invalid JSON: a number out of range (beyond a double)");  // fuzz
  EXPECT_EQ(clientError("[1]"), "expected a JSON object, found array");
  EXPECT_EQ(clientError("{}"), "missing field 'op'");
  EXPECT_EQ(clientError(R"({"op":3})"), "op: expected a string, found an integer");
  EXPECT_EQ(clientError(R"({"op":"dance"})"), "unknown op 'dance'");
  EXPECT_EQ(clientError(R"({"op":"getParameters","parameterNames":[]})"),
            "op 'getParameters' is not supported by this server");
  EXPECT_EQ(clientError(R"({"op":"advertise","channels":[]})"), "op 'advertise' is not supported by this server");
  EXPECT_EQ(clientError(R"({"op":"subscribe"})"), "subscribe: subscriptions: missing");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":{}})"),
            "subscribe: subscriptions: expected an array, found object");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":1},{"id":1,"channelId":2},)"
                        R"({"id":2,"channelId":-1}]})"),
            "subscribe: subscriptions[2].channelId: expected an unsigned 32-bit integer, found an integer");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})"),
            "subscribe: subscriptions[0].id: expected an unsigned 32-bit integer, found an integer");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})"),
            "subscribe: subscriptions[0].id: expected an unsigned 32-bit integer, found number");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":[{"id":1}]})"),
            "subscribe: subscriptions[0].channelId: missing");
  EXPECT_EQ(clientError(R"({"op":"subscribe","subscriptions":[7]})"),
            "subscribe: subscriptions[0]: expected an object, found an integer");
  EXPECT_EQ(clientError(R"({"op":"unsubscribe","subscriptionIds":[1,"2"]})"),
            "unsubscribe: subscriptionIds[1]: expected an unsigned 32-bit integer, found string");
}

TEST(FoxgloveProtocol, ClientBinaryErrorsNameThePlace) {
  EXPECT_EQ(clientBinaryError(""), "empty binary message (expected an opcode byte)");
  EXPECT_EQ(clientBinaryError("\x07"), "unknown binary opcode 0x07");
  EXPECT_EQ(clientBinaryError(std::string("\x01\0\0\0\0", 5)),
            "binary opcode 0x01 (client message data) is not supported by this server");
  EXPECT_EQ(clientBinaryError("\x02\x01\x02"),
            "service call request: service id at byte 1: expected 4 bytes, only 2 left");
  EXPECT_EQ(clientBinaryError(std::string("\x02\x01\0\0\0\x02\0\0\0\x09\0\0\0json", 17)),
            "service call request: encoding at byte 13: expected 9 bytes, only 4 left");
  EXPECT_EQ(clientBinaryError(std::string("\x02\x01\0\0\0\x02\0\0\0\xff\xff\xff\xff", 13)),
            "service call request: encoding at byte 13: expected 4294967295 bytes, only 0 left");
}

TEST(FoxgloveProtocol, ServerMessageErrorsNameThePlace) {
  EXPECT_EQ(serverError(R"({"op":"removeStatus","statusIds":["a"]})"),
            "op 'removeStatus' is not supported by this client");
  EXPECT_EQ(serverError(R"({"op":"serverInfo","name":"x"})"), "serverInfo: capabilities: missing");
  EXPECT_EQ(serverError(R"({"op":"serverInfo","name":"x","capabilities":[],"metadata":{"a":1}})"),
            "serverInfo: metadata.a: expected a string, found an integer");
  EXPECT_EQ(serverError(R"({"op":"status","level":3,"message":""})"), "status: level: expected 0, 1 or 2, found 3");
  EXPECT_EQ(serverError(R"({"op":"advertise","channels":[{"id":1,"topic":"t","encoding":"protobuf",)"
                        R"("schemaName":"S","schema":"%%%%"}]})"),
            "advertise: channels[0].schema: base64: offset 0: byte 0x25 is not a base64 character here");
  EXPECT_EQ(serverError(R"({"op":"advertiseServices","services":[{"id":1,"name":"n","type":"t"}]})"),
            "advertiseServices: services[0]: missing both 'request' and 'requestSchema'");
  EXPECT_EQ(serverError(R"({"op":"serviceCallFailure","serviceId":1,"callId":2})"),
            "serviceCallFailure: message: missing");
  EXPECT_EQ(serverBinaryError(std::string("\x01\x01\0\0\0\x05", 6)),
            "message data: log time at byte 5: expected 8 bytes, only 1 left");
  EXPECT_EQ(serverBinaryError("\x02"), "binary opcode 0x02 (time) is not supported by this client");
  EXPECT_EQ(serverBinaryError("\x09"), "unknown binary opcode 0x09");
}

}  // namespace
}  // namespace tilam::live

#!/usr/bin/env node
// Conformance client for a Foxglove WebSocket server (tilam-robot): connects with the reference npm client
// (@foxglove/ws-protocol's FoxgloveClient over `ws`), checks every advertised protobuf schema, subscribes to the
// given topics, decodes every message against the schema the server advertised, optionally calls one service,
// and writes what it saw to a JSON file. See README.md.
//
// Exit status: 0 every listed topic got at least --min-messages messages and all of them decoded (and the
// service call, if asked for, answered); 1 a check failed (the message says which topic and what); 2 timeout.

import fs from "node:fs";
import { parseArgs } from "node:util";

import pkg from "@foxglove/ws-protocol";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import WebSocket from "ws";

const { FoxgloveClient } = pkg;

const USAGE = `usage: node conformance.mjs --url ws://127.0.0.1:PORT [--token T] [--topics /a,/b]
                         [--min-messages N] [--timeout-s S] [--out result.json]
                         [--call-service NAME [--service-payload JSON]]`;

// protobufjs toObject options for the recorded messages: plain JSON values, every field present.
const TO_OBJECT = { longs: Number, bytes: String, enums: String, defaults: true, arrays: true, objects: true };

function parseCommandLine(argv) {
  const { values } = parseArgs({
    args: argv,
    options: {
      url: { type: "string" },
      token: { type: "string" },
      topics: { type: "string", default: "" },
      "min-messages": { type: "string", default: "1" },
      "timeout-s": { type: "string", default: "10" },
      out: { type: "string" },
      "call-service": { type: "string" },
      "service-payload": { type: "string" },
      help: { type: "boolean", default: false },
    },
    strict: true,
  });
  if (values.help) {
    console.log(USAGE);
    process.exit(0);
  }
  const fail = (message) => {
    throw new Error(`${message}\n${USAGE}`);
  };
  if (!values.url) fail("--url is required");
  if (!/^wss?:\/\//.test(values.url)) fail(`--url ${values.url}: expected ws://host:port`);
  const topics = values.topics
    .split(",")
    .map((t) => t.trim())
    .filter((t) => t.length > 0);
  if (topics.length === 0 && !values["call-service"]) fail("--topics (or --call-service) is required");
  const minMessages = Number(values["min-messages"]);
  if (!Number.isInteger(minMessages) || minMessages < 1) fail("--min-messages: expected an integer >= 1");
  const timeoutS = Number(values["timeout-s"]);
  if (!(timeoutS > 0)) fail("--timeout-s: expected a number of seconds > 0");
  let servicePayload;
  if (values["service-payload"] !== undefined) {
    if (!values["call-service"]) fail("--service-payload needs --call-service");
    try {
      servicePayload = JSON.parse(values["service-payload"]);
    } catch (error) {
      fail(`--service-payload: not JSON (${error.message})`);
    }
  }
  return {
    url: values.url,
    token: values.token,
    topics,
    minMessages,
    timeoutS,
    out: values.out,
    service: values["call-service"],
    servicePayload: servicePayload ?? {},
  };
}

// The protobuf type `schemaName` from a base64 FileDescriptorSet, or an exception saying what is wrong.
function protobufType(schemaBase64, schemaName) {
  const bytes = Buffer.from(schemaBase64 ?? "", "base64");
  if (bytes.length === 0) throw new Error("empty schema");
  const set = descriptor.FileDescriptorSet.decode(bytes);
  const root = protobuf.Root.fromDescriptor(set);
  let type;
  try {
    type = root.lookupType(schemaName);
  } catch {
    const files = set.file.map((f) => f.name).join(", ");
    throw new Error(`the FileDescriptorSet (files: ${files}) does not define ${schemaName}`);
  }
  type.resolveAll();
  return type;
}

// A function from payload bytes to a plain JSON value, for one channel or service message definition.
function decoderFor(encoding, schemaEncoding, schema, schemaName) {
  if (encoding === "json") {
    const text = new TextDecoder("utf-8", { fatal: true });
    return (data) => JSON.parse(text.decode(data));
  }
  if (encoding === "protobuf") {
    if (schemaEncoding !== undefined && schemaEncoding !== "protobuf") {
      throw new Error(`schemaEncoding is "${schemaEncoding}", expected "protobuf"`);
    }
    const type = protobufType(schema, schemaName);
    return (data) => type.toObject(type.decode(bytesOf(data)), TO_OBJECT);
  }
  throw new Error(`unsupported message encoding "${encoding}"`);
}

function encoderFor(encoding, definition, schemaName) {
  if (encoding === "json") return (value) => new TextEncoder().encode(JSON.stringify(value));
  if (encoding === "protobuf") {
    const type = protobufType(definition?.schema, schemaName);
    return (value) => {
      const problem = type.verify(value);
      if (problem) throw new Error(`--service-payload does not fit ${schemaName}: ${problem}`);
      return type.encode(type.fromObject(value)).finish();
    };
  }
  throw new Error(`unsupported request encoding "${encoding}"`);
}

function bytesOf(view) {
  return new Uint8Array(view.buffer, view.byteOffset, view.byteLength);
}

function redactedUrl(url) {
  const u = new URL(url);
  if (u.search) u.search = "?<redacted>";
  return u.toString();
}

function run(options) {
  const result = {
    outcome: "running",
    message: "",
    url: redactedUrl(options.url),
    minMessages: options.minMessages,
    serverInfo: null,
    channels: [],
    services: [],
    topics: Object.fromEntries(
      options.topics.map((t) => [t, { advertised: false, count: 0, first: null, last: null }]),
    ),
    service: options.service
      ? { name: options.service, request: options.servicePayload, answered: false, response: null }
      : null,
  };

  const headers = options.token ? { Authorization: `Bearer ${options.token}` } : {};
  const ws = new WebSocket(options.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], { headers });
  const client = new FoxgloveClient({ ws });
  const subscriptions = new Map(); // subscription id -> { topic, decode, schemaName }
  let finished = false;
  let serviceCallSent = false;
  const serviceResponseDefinitions = new Map(); // service id -> advertised response definition
  const CALL_ID = 1;

  const finish = (outcome, code, message) => {
    if (finished) return;
    finished = true;
    clearTimeout(timer);
    result.outcome = outcome;
    result.message = message;
    if (options.out) fs.writeFileSync(options.out, `${JSON.stringify(result, null, 2)}\n`);
    (code === 0 ? console.log : console.error)(`conformance: ${outcome}: ${message}`);
    try {
      client.close();
    } catch {
      // already closed
    }
    process.exit(code);
  };
  const fail = (message) => finish("failed", 1, message);

  const checkDone = () => {
    const short = options.topics.filter((t) => result.topics[t].count < options.minMessages);
    const serviceDone = !options.service || result.service.answered;
    if (short.length === 0 && serviceDone) {
      const counts = options.topics.map((t) => `${t} ${result.topics[t].count}`).join(", ");
      finish("ok", 0, `${counts || "no topics"}${options.service ? `; service ${options.service} answered` : ""}`);
    }
  };

  const timer = setTimeout(() => {
    const short = options.topics
      .filter((t) => result.topics[t].count < options.minMessages)
      .map((t) => {
        const s = result.topics[t];
        return s.advertised ? `${t}: ${s.count} of ${options.minMessages} messages` : `${t}: never advertised`;
      });
    if (options.service && !result.service.answered) {
      short.push(
        serviceCallSent ? `service ${options.service}: no response` : `service ${options.service}: never advertised`,
      );
    }
    finish("timeout", 2, `after ${options.timeoutS} s: ${short.join("; ")}`);
  }, options.timeoutS * 1000);

  // ws reports an HTTP refusal (e.g. 401 for a wrong token) as an error "Unexpected server response: 401".
  client.on("error", (error) => fail(`connection error: ${error?.message ?? error}`));
  client.on("close", (event) =>
    fail(`connection closed by the server (code ${event.code}${event.reason ? `, ${event.reason}` : ""})`),
  );
  client.on("open", () => {
    if (ws.protocol !== FoxgloveClient.SUPPORTED_SUBPROTOCOL) {
      fail(`server selected subprotocol "${ws.protocol}", expected ${FoxgloveClient.SUPPORTED_SUBPROTOCOL}`);
    }
  });
  client.on("serverInfo", (info) => {
    result.serverInfo = info;
  });
  client.on("status", (status) => {
    (result.statusMessages ??= []).push(status);
  });

  client.on("advertise", (channels) => {
    for (const channel of channels) {
      const record = {
        id: channel.id,
        topic: channel.topic,
        encoding: channel.encoding,
        schemaName: channel.schemaName,
        schemaEncoding: channel.schemaEncoding ?? null,
        schemaCheck: "not checked",
      };
      result.channels.push(record);
      let decode = null;
      try {
        decode = decoderFor(channel.encoding, channel.schemaEncoding, channel.schema, channel.schemaName);
        record.schemaCheck = "ok";
      } catch (error) {
        record.schemaCheck = error.message;
        // A protobuf schema a viewer cannot use is a failure on any channel; other encodings only matter
        // on the listed topics.
        if (channel.encoding === "protobuf" || options.topics.includes(channel.topic)) {
          fail(`channel ${channel.topic} (${channel.schemaName}): ${error.message}`);
          return;
        }
      }
      if (!options.topics.includes(channel.topic)) continue;
      const topic = result.topics[channel.topic];
      topic.advertised = true;
      topic.encoding = channel.encoding;
      topic.schemaName = channel.schemaName;
      const subscriptionId = client.subscribe(channel.id);
      subscriptions.set(subscriptionId, { topic: channel.topic, decode, schemaName: channel.schemaName });
    }
  });

  client.on("unadvertise", (channelIds) => {
    for (const [subscriptionId, sub] of subscriptions) {
      const channel = result.channels.find((c) => c.topic === sub.topic && channelIds.includes(c.id));
      if (channel) subscriptions.delete(subscriptionId);
    }
  });

  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const sub = subscriptions.get(subscriptionId);
    if (!sub) return; // a message still in flight after an unadvertise
    const topic = result.topics[sub.topic];
    let value;
    try {
      value = sub.decode(data);
    } catch (error) {
      fail(`topic ${sub.topic}: message ${topic.count + 1} (${data.byteLength} bytes) does not decode as ` +
           `${sub.schemaName}: ${error.message}`);
      return;
    }
    topic.count += 1;
    const entry = { logTimeNs: timestamp.toString(), bytes: data.byteLength, message: value };
    if (topic.first === null) topic.first = entry;
    topic.last = entry;
    checkDone();
  });

  client.on("advertiseServices", (services) => {
    for (const s of services) {
      result.services.push({ id: s.id, name: s.name, type: s.type });
      serviceResponseDefinitions.set(s.id, s.response ?? null);
    }
    if (!options.service || serviceCallSent) return;
    const service = services.find((s) => s.name === options.service);
    if (!service) return;
    const encoding = service.request?.encoding ?? (result.serverInfo?.supportedEncodings ?? [])[0] ?? "json";
    let data;
    try {
      const encode = encoderFor(encoding, service.request, service.request?.schemaName ?? service.type);
      data = encode(options.servicePayload);
    } catch (error) {
      fail(`service ${options.service}: ${error.message}`);
      return;
    }
    result.service.id = service.id;
    result.service.encoding = encoding;
    serviceCallSent = true;
    client.sendServiceCallRequest({ serviceId: service.id, callId: CALL_ID, encoding, data });
  });

  client.on("serviceCallResponse", (response) => {
    if (!options.service || response.callId !== CALL_ID || response.serviceId !== result.service.id) return;
    try {
      result.service.responseEncoding = response.encoding;
      result.service.response = decodeServiceResponse(response, serviceResponseDefinitions.get(response.serviceId));
      result.service.answered = true;
    } catch (error) {
      fail(`service ${options.service}: the response (${response.data.byteLength} bytes, ` +
           `${response.encoding}) does not decode: ${error.message}`);
      return;
    }
    checkDone();
  });

  client.on("serviceCallFailure", (failure) => {
    if (failure.callId !== CALL_ID) return;
    fail(`service ${options.service}: the server answered with a failure: ${failure.message}`);
  });
}

function decodeServiceResponse(response, definition) {
  if (response.encoding === "protobuf") {
    const schemaName = definition?.schemaName;
    if (!schemaName) throw new Error("the service advertised no protobuf response schema");
    return decoderFor("protobuf", definition.schemaEncoding, definition.schema, schemaName)(bytesOf(response.data));
  }
  return decoderFor(response.encoding)(bytesOf(response.data));
}

let options;
try {
  options = parseCommandLine(process.argv.slice(2));
} catch (error) {
  console.error(`conformance: ${error.message}`);
  process.exit(1);
}
run(options);

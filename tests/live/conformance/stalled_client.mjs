// A client that subscribes to every channel and then never reads again: its socket is paused, so the server's
// data for it piles up in the server's buffers (the load test's stalled client). It stays connected until it
// gets SIGTERM or --seconds pass.
//
//   node stalled_client.mjs --url ws://127.0.0.1:PORT [--token T] [--seconds S]

import WebSocket from "ws";

const args = Object.fromEntries(
  process.argv.slice(2).reduce((pairs, v, i, all) => (i % 2 === 0 ? [...pairs, [v.replace(/^--/, ""), all[i + 1]]] : pairs), []),
);
if (!args.url) {
  console.error("usage: node stalled_client.mjs --url ws://HOST:PORT [--token T] [--seconds S]");
  process.exit(1);
}
const headers = args.token ? { Authorization: `Bearer ${args.token}` } : {};
const ws = new WebSocket(args.url, ["foxglove.websocket.v1"], { headers });
let subscribed = false;
ws.on("message", (data, isBinary) => {
  if (isBinary || subscribed) return;
  const msg = JSON.parse(data.toString());
  if (msg.op !== "advertise") return;
  ws.send(JSON.stringify({ op: "subscribe", subscriptions: msg.channels.map((c, i) => ({ id: i + 1, channelId: c.id })) }));
  subscribed = true;
  // From here on nothing is read: the kernel's receive buffer fills, then the server's send buffer.
  setTimeout(() => ws._socket.pause(), 50);
  console.log(`stalled_client: subscribed to ${msg.channels.length} channels, no longer reading`);
});
ws.on("error", (e) => {
  console.error(`stalled_client: ${e.message}`);
  process.exit(1);
});
setTimeout(() => process.exit(0), 1000 * Number(args.seconds ?? 600));
process.on("SIGTERM", () => process.exit(0));

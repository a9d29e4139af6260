// A live Foxglove client made of Foxglove's own libraries: @foxglove/ws-protocol's
// FoxgloveClient (over the `ws` WebSocket) connects to a Foxglove WebSocket server,
// subscribes to the named topics as they are advertised, and decodes each message with
// the advertised ros2msg schema (@foxglove/rosmsg + rosmsg2-serialization, ros2_json.mjs).
//
//   node live_client.mjs <ws://host:port> <seconds> <topic>[,<topic>...] [--stall-after N]
//                        [--subprotocol NAME]
//
// Output, one JSON line per message as received (values as ros2_json.mjs plain()):
//   {"topic": "/x", "log_time": "<ns>", "message": {...}}
// then {"done": true, "received": N, "channels": [...advertised topics], "subprotocol": "..."}
// after <seconds> (subprotocol: the one the server chose).
// --stall-after N: after N messages the client stops reading its socket (a client that
// hangs) and keeps the connection open until <seconds> have passed.
// --subprotocol NAME: the only WebSocket subprotocol offered (default foxglove.sdk.v1, the
// name foxglove-sdk servers and foxglove_bridge 3.x use; ws-protocol's own client and older
// Foxglove apps and Lichtblick offer foxglove.websocket.v1: the same messages).
// Exit code 2 with one line on stderr when it cannot connect or decode.
import WebSocket from "ws";
import wsProtocol from "@foxglove/ws-protocol";
import { cdrReader, plain } from "./ros2_json.mjs";

const { FoxgloveClient } = wsProtocol;   // a CommonJS package

const args = process.argv.slice(2);
const stallAt = args.indexOf("--stall-after");
const stallAfter = stallAt >= 0 ? Number(args.splice(stallAt, 2)[1]) : Infinity;
const subprotocolAt = args.indexOf("--subprotocol");
const subprotocol = subprotocolAt >= 0 ? args.splice(subprotocolAt, 2)[1] : "foxglove.sdk.v1";
if (args.length !== 3) {
  process.stderr.write("usage: node live_client.mjs <ws url> <seconds> <topic,...> [--stall-after N] "
                       + "[--subprotocol NAME]\n");
  process.exit(2);
}
const [url, seconds, topicList] = args;
const wanted = new Set(topicList.split(","));

function fail(text) {
  process.stderr.write(`live_client.mjs: ${String(text).replace(/\s+/g, " ")}\n`);
  process.exit(2);
}

// the client library leaves the subprotocol to the WebSocket it is given (ws-protocol >= 0.7.5)
const ws = new WebSocket(url, [subprotocol]);
const client = new FoxgloveClient({ ws });
const subscriptions = new Map();      // subscription id -> {topic, reader}
const advertised = [];
let received = 0;
let stalled = false;

client.on("error", (error) => fail(`${url}: ${error?.message ?? error}`));
client.on("advertise", (channels) => {
  for (const channel of channels) {
    advertised.push(channel.topic);
    if (!wanted.has(channel.topic)) {
      continue;
    }
    try {
      const reader = cdrReader(channel.topic, channel.encoding, channel.schemaEncoding, channel.schema);
      subscriptions.set(client.subscribe(channel.id), { topic: channel.topic, reader });
    } catch (error) {
      fail(error.message);
    }
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  if (stalled) {
    return;
  }
  const { topic, reader } = subscriptions.get(subscriptionId);
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  let message;
  try {
    message = reader.readMessage(bytes);
  } catch (error) {
    fail(`${topic}: cannot decode: ${error.message}`);
  }
  process.stdout.write(JSON.stringify({ topic, log_time: plain(timestamp), message: plain(message) }) + "\n");
  received += 1;
  if (received >= stallAfter) {
    stalled = true;
    ws._socket.pause();          // stop reading: the server's queue for this client fills
  }
});

setTimeout(() => {
  const end = () => process.stdout.write(
    JSON.stringify({ done: true, received, channels: advertised, subprotocol: ws.protocol }) + "\n", () => process.exit(0));
  ws.once("close", end);
  client.close();               // a closing handshake (a stalled socket may never finish it)
  setTimeout(end, 1000);
}, Number(seconds) * 1000);

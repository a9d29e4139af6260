// Read a clutch-hil MCAP bag with Foxglove's own libraries and print every message as JSON.
//
//   node read_bag.mjs <file.mcap>
//
// @mcap/core (McapIndexedReader: summary, chunk indexes, CRCs) reads the file; chunks may be
// uncompressed, zstd (@foxglove/wasm-zstd) or lz4 (@foxglove/wasm-lz4), the compressions
// clutch_bag's BagWriter writes. For each ros2msg schema, @foxglove/rosmsg parse(text,
// {ros2: true}) builds the definitions and @foxglove/rosmsg2-serialization MessageReader
// decodes the CDR payloads. This is the code path of Foxglove Studio.
//
// Output, one JSON line per message in log-time order:
//   {"topic": "/x", "log_time": "<ns>", "message": {...}}
// BigInt (log_time, int64/uint64 fields) -> number when it is a safe integer, else a decimal
// string; typed arrays -> plain arrays; non-finite floats -> "NaN", "Infinity", "-Infinity"
// (JSON has no literal for them). Time/Duration fields are {sec, nanosec} (the default ROS 2
// timeType of MessageReader).
// Exit code 2 with one line on stderr when the file cannot be read or decoded.
import { open } from "node:fs/promises";
import { hasMcapPrefix, McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

await Promise.all([zstd.isLoaded, lz4.isLoaded]);

const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => lz4(data, Number(size)),
};

function plain(value) {
  if (typeof value === "bigint") {
    const n = Number(value);
    return Number.isSafeInteger(n) ? n : value.toString();
  }
  if (typeof value === "number") {
    return Number.isFinite(value) ? value : String(value);
  }
  if (ArrayBuffer.isView(value) || Array.isArray(value)) {
    return Array.from(value, plain);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

function decoderFor(channel, schema) {
  if (channel.messageEncoding !== "cdr") {
    throw new Error(`channel ${channel.topic}: message encoding ${channel.messageEncoding}, not cdr`);
  }
  if (schema === undefined || schema.encoding !== "ros2msg") {
    throw new Error(`channel ${channel.topic}: schema ${schema?.encoding ?? "missing"}, not ros2msg`);
  }
  const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
  return new MessageReader(definitions);
}

async function main(path) {
  const file = await open(path, "r");
  try {
    const readable = {
      size: async () => BigInt((await file.stat()).size),
      read: async (offset, length) => {
        const buffer = new Uint8Array(Number(length));
        const { bytesRead } = await file.read(buffer, 0, buffer.length, Number(offset));
        if (bytesRead !== buffer.length) {
          throw new Error(`short read at offset ${offset}`);
        }
        return buffer;
      },
    };
    const size = (await file.stat()).size;
    if (size < 8 || !hasMcapPrefix(new DataView((await readable.read(0n, 8n)).buffer))) {
      throw new Error("not an MCAP file (no MCAP magic at the start)");
    }
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    for (const index of reader.chunkIndexes) {
      if (index.compression !== "" && !(index.compression in decompressHandlers)) {
        throw new Error(`unsupported chunk compression ${index.compression}`);
      }
    }
    const decoders = new Map();
    for (const [id, channel] of reader.channelsById) {
      decoders.set(id, decoderFor(channel, reader.schemasById.get(channel.schemaId)));
    }
    const lines = [];
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      const decoded = decoders.get(message.channelId).readMessage(message.data);
      lines.push(JSON.stringify({
        topic: channel.topic, log_time: plain(message.logTime), message: plain(decoded),
      }));
      if (lines.length >= 1000) {
        process.stdout.write(lines.join("\n") + "\n");
        lines.length = 0;
      }
    }
    if (lines.length > 0) {
      process.stdout.write(lines.join("\n") + "\n");
    }
  } finally {
    await file.close();
  }
}

const args = process.argv.slice(2);
if (args.length !== 1) {
  process.stderr.write("usage: node read_bag.mjs <file.mcap>\n");
  process.exitCode = 2;
} else {
  try {
    await main(args[0]);
  } catch (error) {
    const text = String(error?.message ?? error).replace(/\s+/g, " ");
    process.stderr.write(`read_bag.mjs: cannot read ${args[0]}: ${text}\n`);
    process.exitCode = 2;
  }
}

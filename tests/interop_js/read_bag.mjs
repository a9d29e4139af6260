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
// Output, one JSON line per message in log-time order (values as ros2_json.mjs plain()):
//   {"topic": "/x", "log_time": "<ns>", "message": {...}}
// Exit code 2 with one line on stderr when the file cannot be read or decoded.
import { open } from "node:fs/promises";
import { hasMcapPrefix, McapIndexedReader } from "@mcap/core";
import { cdrReader, plain } from "./ros2_json.mjs";
import zstd from "@foxglove/wasm-zstd";
import lz4 from "@foxglove/wasm-lz4";

await Promise.all([zstd.isLoaded, lz4.isLoaded]);

const decompressHandlers = {
  zstd: (data, size) => zstd.decompress(data, Number(size)),
  lz4: (data, size) => lz4(data, Number(size)),
};

function decoderFor(channel, schema) {
  return cdrReader(channel.topic, channel.messageEncoding, schema?.encoding,
                   schema === undefined ? "" : new TextDecoder().decode(schema.data));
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

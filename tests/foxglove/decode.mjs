// Reads an MCAP recording the way Foxglove does, with Foxglove's own libraries: @mcap/core's indexed
// reader (zstd chunks through @foxglove/wasm-zstd, CRCs checked), each ros2msg schema parsed by
// @foxglove/rosmsg and every CDR message decoded by @foxglove/rosmsg2-serialization (what Foxglove's
// parseChannel does for message encoding `cdr` with schema encoding `ros2msg`).
//
//   node decode.mjs FILE.mcap [--messages]
//
// Prints one JSON object: {"statistics": {...}, "topics": {topic: {"schema", "count"}}, and with
// --messages "messages": {topic: [every decoded message, in log-time order]}}. Exits 1, naming the
// file, channel and schema, when a schema does not parse or a message does not decode; 2 on bad usage.

import { open } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import zstd from "@foxglove/wasm-zstd";

function fail(code, text) {
  process.stderr.write(`decode.mjs: ${text}\n`);
  process.exit(code);
}

/** @mcap/core's IReadable over a file handle. */
function readable(handle) {
  return {
    size: async () => BigInt((await handle.stat()).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      const { bytesRead } = await handle.read(buf, 0, buf.length, Number(offset));
      if (bytesRead !== buf.length) {
        throw new Error(`short read: ${bytesRead} of ${buf.length} bytes at offset ${offset}`);
      }
      return buf;
    },
  };
}

/** Decoded values as JSON: typed arrays as arrays, bigints as numbers (NaN and ±Inf become null). */
function plain(value) {
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

const args = process.argv.slice(2);
const withMessages = args.includes("--messages");
const files = args.filter((a) => a !== "--messages");
if (files.length !== 1 || files[0].startsWith("--")) {
  fail(2, "usage: node decode.mjs FILE.mcap [--messages]");
}
const file = files[0];

await zstd.isLoaded;
let handle;
try {
  handle = await open(file, "r");
} catch (err) {
  fail(1, `${file}: ${err.message}`);
}
let reader;
try {
  reader = await McapIndexedReader.Initialize({
    readable: readable(handle),
    decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
  });
} catch (err) {
  fail(1, `${file}: not a readable indexed MCAP file: ${err.message}`);
}

const decoders = new Map(); // channel id → MessageReader
const topics = {};
const messages = {};
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  const where = `${file}: channel ${channel.topic} (schema ${schema?.name ?? "none"})`;
  if (channel.messageEncoding !== "cdr" || schema?.encoding !== "ros2msg") {
    fail(1, `${where}: message encoding ${channel.messageEncoding} with schema encoding ` +
      `${schema?.encoding ?? "none"}; expected cdr with ros2msg`);
  }
  try {
    const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
    decoders.set(channel.id, new MessageReader(definitions));
  } catch (err) {
    fail(1, `${where}: schema does not parse: ${err.message}`);
  }
  topics[channel.topic] = { schema: schema.name, count: 0 };
  if (withMessages) messages[channel.topic] = [];
}

try {
  for await (const record of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(record.channelId);
    let decoded;
    try {
      decoded = decoders.get(record.channelId).readMessage(record.data);
    } catch (err) {
      fail(1, `${file}: channel ${channel.topic}: message ${record.sequence} at log time ` +
        `${record.logTime} does not decode: ${err.message}`);
    }
    topics[channel.topic].count += 1;
    if (withMessages) messages[channel.topic].push(plain(decoded));
  }
} catch (err) {
  fail(1, `${file}: reading messages failed: ${err.message}`);
}
await handle.close();

const stats = reader.statistics;
const channelCounts = {};
for (const [id, n] of stats?.channelMessageCounts ?? []) {
  channelCounts[reader.channelsById.get(id)?.topic ?? `channel ${id}`] = Number(n);
}
const out = {
  statistics: stats && { messageCount: Number(stats.messageCount), channelMessageCounts: channelCounts },
  topics,
};
if (withMessages) out.messages = messages;
process.stdout.write(JSON.stringify(out) + "\n");

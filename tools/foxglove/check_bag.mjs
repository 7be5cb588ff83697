#!/usr/bin/env node
// Reads a pa10 bag (a rosbag2 directory or one .mcap file) with the libraries Foxglove itself
// reads MCAP with: @mcap/core's indexed reader (what Foxglove uses for a seekable file), the zstd
// and lz4 chunk decompression of @mcap/support, the ros2msg schema parser of @foxglove/rosmsg
// ({ ros2: true }) and the CDR message reader of @foxglove/rosmsg2-serialization, as Foxglove
// parses a channel of schema encoding "ros2msg" and message encoding "cdr".
//
// Prints one JSON object: per topic the schema, the count, the messages that failed to decode
// or left bytes after the message other than the zero padding to a 4-byte boundary (a schema that
// does not match its payload), and a summary of what a
// viewer draws from it (joint positions; markers: frames, types, poses, scales, colours; the
// URDF's size). Exit status 0 when every message of every channel decodes whole, 1 when one
// does not, 2 on bad input (one line on stderr).
//
// Usage: node tools/foxglove/check_bag.mjs BAG [--values TOPIC]...   (--values: every message's
// position, velocity and effort of a JointState topic, for a comparison with another reader)
import { open, readdir, stat } from "node:fs/promises";
import path from "node:path";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

class FileReadable {
  constructor(handle) { this.handle = handle; }
  async size() { return BigInt((await this.handle.stat()).size); }
  async read(offset, size) {
    const buffer = new Uint8Array(Number(size));
    const { bytesRead } = await this.handle.read(buffer, 0, buffer.length, Number(offset));
    if (bytesRead !== buffer.length) throw new Error(`short read at ${offset}: ${bytesRead} of ${size} bytes`);
    return buffer;
  }
}

function fail(text) {
  process.stderr.write(`check_bag: ${text}\n`);
  process.exit(2);
}

async function mcapFiles(bag) {
  let info;
  try { info = await stat(bag); } catch { fail(`${bag}: no such file or directory`); }
  if (info.isFile()) return [bag];
  const files = (await readdir(bag)).filter((f) => f.endsWith(".mcap")).sort().map((f) => path.join(bag, f));
  if (files.length === 0) fail(`${bag}: no .mcap file in the directory`);
  return files;
}

// What a viewer draws, per message type (the fields Foxglove's 3D panel reads).
const SUMMARIES = {
  "sensor_msgs/msg/JointState": (m, s) => {
    s.names ??= m.name;
    s.frames = (s.frames ?? 0) + 1;
    s.first_position ??= Array.from(m.position);
    s.last_position = Array.from(m.position);
  },
  "visualization_msgs/msg/MarkerArray": (m, s) => {
    s.arrays = (s.arrays ?? 0) + 1;
    s.markers = (s.markers ?? 0) + m.markers.length;
    s.frame_ids ??= [];
    s.types ??= [];
    s.bad ??= [];
    for (const k of m.markers) {
      if (!s.frame_ids.includes(k.header.frame_id)) s.frame_ids.push(k.header.frame_id);
      if (!s.types.includes(k.type)) s.types.push(k.type);
      const o = k.pose.orientation;
      const norm = Math.hypot(o.x, o.y, o.z, o.w);
      const finite = [k.pose.position.x, k.pose.position.y, k.pose.position.z, o.x, o.y, o.z, o.w]
        .every(Number.isFinite);
      const why = !finite ? "pose not finite" : Math.abs(norm - 1) > 1e-6 ? `quaternion norm ${norm}`
        : !(k.scale.x > 0 && k.scale.y > 0 && k.scale.z > 0) ? "scale not positive"
        : !(k.color.a > 0) ? "transparent (alpha 0)" : k.action !== 0 ? `action ${k.action}, not ADD` : null;
      if (why && s.bad.length < 5) s.bad.push(`${k.ns}/${k.id}: ${why}`);
    }
  },
  "std_msgs/msg/String": (m, s) => {
    s.first_chars ??= m.data.slice(0, 40);
    s.length = m.data.length;
  },
};

async function main() {
  const args = process.argv.slice(2);
  const values = new Set();
  const bags = [];
  for (let i = 0; i < args.length; i++) {
    if (args[i] === "--values") { if (!args[i + 1]) fail("--values needs a topic"); values.add(args[++i]); }
    else if (args[i].startsWith("-")) fail(`unknown option ${args[i]}`);
    else bags.push(args[i]);
  }
  if (bags.length !== 1) fail("usage: check_bag.mjs BAG [--values TOPIC]...");
  const decompressHandlers = await loadDecompressHandlers();
  const topics = {};
  let broken = 0;
  for (const file of await mcapFiles(bags[0])) {
    const handle = await open(file, "r");
    let reader;
    try {
      reader = await McapIndexedReader.Initialize({ readable: new FileReadable(handle), decompressHandlers });
    } catch (error) {
      await handle.close();
      // (Foxglove itself would read such a file from start to end; a bag cut short, e.g. by a
      // killed recorder, has no summary and no index: pa10 bag recover writes a whole copy)
      fail(`${file}: not a readable indexed MCAP file (${error.message}); ` +
           "if the bag was cut short, `pa10 bag recover BAG` writes a whole copy beside it");
    }
    const channels = new Map();
    for (const [id, channel] of reader.channelsById) {
      const schema = reader.schemasById.get(channel.schemaId);
      const entry = topics[channel.topic] ??= {
        schema: schema?.name ?? null, schema_encoding: schema?.encoding ?? null,
        message_encoding: channel.messageEncoding, count: 0, errors: 0, trailing_bytes: 0,
        first_error: null, summary: {},
      };
      let decode = null;
      if (channel.messageEncoding !== "cdr" || schema?.encoding !== "ros2msg") {
        entry.first_error ??= `channel ${channel.topic}: ${channel.messageEncoding}/${schema?.encoding}, not cdr/ros2msg`;
      } else {
        try {
          const messageReader = new MessageReader(parse(new TextDecoder().decode(schema.data), { ros2: true }));
          decode = (data) => {
            const message = messageReader.readMessage(data);
            return [message, messageReader.lastReadHadTrailingBytes() ? data.subarray(messageReader.lastReadByteLength()) : null];
          };
        } catch (error) {
          entry.first_error ??= `schema ${schema.name}: ${error.message}`;
        }
      }
      channels.set(id, { entry, decode, summarize: SUMMARIES[schema?.name], values: values.has(channel.topic) });
    }
    for await (const record of reader.readMessages({ validateCrcs: true })) {
      const { entry, decode, summarize, values: keep } = channels.get(record.channelId);
      entry.count += 1;
      if (!decode) { entry.errors += 1; continue; }
      let message, trailing;
      try {
        [message, trailing] = decode(record.data);
      } catch (error) {
        entry.errors += 1;
        entry.first_error ??= `message at ${record.logTime}: ${error.message}`;
        continue;
      }
      // The serializer pads a payload to a multiple of 4 bytes with zeros (Fast DDS does; so do
      // rosbag2's bags): up to 3 zero bytes to that boundary are padding, anything else is a
      // schema that does not describe its payload.
      if (trailing && !(trailing.length < 4 && record.data.length % 4 === 0 && trailing.every((b) => b === 0))) {
        entry.trailing_bytes += 1;
        entry.first_error ??= `message at ${record.logTime}: ${trailing.length} bytes left after the message`;
      }
      try {
        if (summarize) summarize(message, entry.summary);
        if (keep) {
          entry.values ??= { position: [], velocity: [], effort: [] };
          for (const field of ["position", "velocity", "effort"]) entry.values[field].push(Array.from(message[field]));
        }
      } catch (error) {
        entry.errors += 1;
        entry.first_error ??= `message at ${record.logTime}: not the fields of ${entry.schema} (${error.message})`;
      }
    }
    await handle.close();
  }
  for (const entry of Object.values(topics)) {
    if (entry.errors || entry.trailing_bytes || entry.first_error || entry.summary.bad?.length) broken += 1;
  }
  // exitCode, not exit(): a large report to a pipe is written asynchronously
  process.stdout.write(JSON.stringify({ bag: bags[0], topics, broken_topics: broken }) + "\n");
  process.exitCode = broken ? 1 : 0;
}

main().catch((error) => fail(error.message));

// Opens an rmc recording with @mcap/core (the reference TypeScript reader Foxglove uses) both ways: the stream
// reader (every record in order, CRCs validated) and the indexed reader (summary, chunk indexes, messages
// through the indexes, as Foxglove reads a file), and decodes messages of every schema with Foxglove's ros2msg
// parser and CDR deserializer (@foxglove/rosmsg, @foxglove/rosmsg2-serialization).
//   node check_recording.mjs FILE.mcap ROBOT
// Prints one JSON line with what it found; exit 1 (with the reason on stderr) when a check fails.
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { open, readFile } from "node:fs/promises";

const [file, robot] = process.argv.slice(2);
const failures = [];
const check = (ok, what) => { console.error(`${ok ? "ok" : "FAILED"}: ${what}`); if (!ok) failures.push(what); };

// 1. Stream reader: every record, CRCs checked.
const bytes = await readFile(file);
const stream = new McapStreamReader({ validateCrcs: true });
stream.append(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength));
const counts = {};
let record;
let streamMessages = 0;
while ((record = stream.nextRecord()) !== undefined) {
  counts[record.type] = (counts[record.type] ?? 0) + 1;
  if (record.type === "Message") streamMessages++;
}
check(stream.done(), "the stream reader reached the end of the file (magic, header, records, footer)");

// 2. Indexed reader.
const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buffer = new Uint8Array(Number(size));
    await handle.read(buffer, 0, Number(size), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({ readable });
const channels = [...reader.channelsById.values()];
check(channels.length > 0, `${channels.length} channels`);
for (const c of channels) {
  const schema = reader.schemasById.get(c.schemaId);
  check(c.schemaId !== 0 && schema !== undefined && schema.data.byteLength > 0 && schema.encoding === "ros2msg",
        `channel ${c.topic} has a ros2msg schema (${schema?.name})`);
  check(c.messageEncoding === "cdr", `channel ${c.topic} message encoding cdr`);
}
const topics = channels.map((c) => c.topic);
check(topics.some((t) => t.includes("joint_state")), `a topic with "joint_state" (${topics.join(", ")})`);
check(topics.some((t) => t.includes("torque_command")), `a topic with "torque_command"`);
check(reader.statistics !== undefined && reader.statistics.messageCount === BigInt(streamMessages),
      `statistics count ${reader.statistics?.messageCount} equals the ${streamMessages} messages read`);

// 3. Messages through the indexes, decoded with each channel's schema.
const decoders = new Map();
for (const c of channels) {
  const schema = reader.schemasById.get(c.schemaId);
  decoders.set(c.id, new MessageReader(parse(new TextDecoder().decode(schema.data), { ros2: true })));
}
const decoded = {};
let indexed = 0, lastLogTime = 0n, ordered = true, firstJointState = null;
for await (const m of reader.readMessages()) {
  indexed++;
  if (m.logTime < lastLogTime) ordered = false;
  lastLogTime = m.logTime;
  const c = reader.channelsById.get(m.channelId);
  if ((decoded[c.topic] ?? 0) < 3) {
    const value = decoders.get(m.channelId).readMessage(m.data);
    decoded[c.topic] = (decoded[c.topic] ?? 0) + 1;
    if (c.topic === `rmc/${robot}/joint_state` && firstJointState === null) firstJointState = value;
  }
}
check(indexed === streamMessages, `the indexed reader read ${indexed} messages, as many as the stream`);
check(ordered, "messages come in log-time order");
check(Object.keys(decoded).length === channels.length, `decoded messages of every channel (${Object.keys(decoded).length})`);
check(firstJointState !== null && firstJointState.robot === robot && firstJointState.q.length === 7 &&
      typeof firstJointState.step === "bigint",
      `rmc/${robot}/joint_state decodes: robot ${firstJointState?.robot}, ${firstJointState?.q?.length} joints, step ${firstJointState?.step}`);
console.log(JSON.stringify({ channels: topics, messages: indexed, records: counts }));
await handle.close();
process.exit(failures.length ? 1 : 0);

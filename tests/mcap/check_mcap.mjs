// Reads a palm MCAP recording with the official MCAP library (@mcap/core) and prints one JSON line
// of what it found; exit status 1 with a message when the file does not read.
//
//   node check_mcap.mjs FILE            the whole file, through its summary and index
//                                       (McapIndexedReader: footer, summary, chunk indexes)
//   node check_mcap.mjs FILE --stream   record by record from the start (McapStreamReader), up to
//                                       the first incomplete record: how a file cut short by a
//                                       SIGKILL is read
//   node check_mcap.mjs FILE --dump T   the SHA-1 of each message of topic T, in log-time order,
//                                       one per line (through the index)
//   node check_mcap.mjs FILE --commands "finger,step,hex" of the last palm/finger/command of each
//                                       finger and step, its CDR bytes with stamp_ns (bytes
//                                       20..27: the writer's wall clock) zeroed, one per line
//
//   node check_mcap.mjs FILE --poses    "step,x,y,theta" of every palm/object/state message, as
//                                       decoded from its omgidl schema (numbers to the last bit)
//
// Every message is decoded with its channel's schema, parsed by @foxglove/omgidl-parser (the IDL
// text, the schema's name its root type) and read by @foxglove/omgidl-serialization, as Foxglove
// decodes it. The JSON: schemas (name, encoding, whether the data holds "module palm", the types
// the parser found), channels (topic, message encoding, schema name), per topic the message
// count, the messages decoded and those that did not decode (with the first error), the finger ids
// seen (the decoded @key finger_id) and whether every message's CDR header says CDR_LE, and the
// first and last log times.
import { createHash } from "node:crypto";
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { decompress } from "fzstd";

const [file, mode, topic] = process.argv.slice(2);
const decompressHandlers = { zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))) };

// One omgidl reader per schema: its text parsed, its name the root type.
const readers = new Map();
function readerOf(schema) {
  if (!readers.has(schema.id)) {
    if (schema.encoding !== "omgidl") throw new Error(`schema ${schema.name}: encoding ${schema.encoding}`);
    const definitions = parseIDL(new TextDecoder().decode(schema.data));
    readers.set(schema.id, { reader: new MessageReader(schema.name, definitions), types: definitions.length });
  }
  return readers.get(schema.id);
}

function decode(schemas, channels, m) {
  const ch = channels.get(m.channelId);
  return readerOf(schemas.get(ch.schemaId)).reader.readMessage(m.data);
}

function summarise(schemas, channels, messages) {
  const topics = {};
  let first = null;
  let last = null;
  for (const m of messages) {
    const ch = channels.get(m.channelId);
    const t = (topics[ch.topic] ??= { messages: 0, decoded: 0, undecoded: 0, cdr_le: true, finger_ids: [] });
    t.messages += 1;
    if (!(m.data[0] === 0x00 && m.data[1] === 0x01)) t.cdr_le = false;
    let value = null;
    try {
      value = decode(schemas, channels, m);
      t.decoded += 1;
    } catch (e) {
      t.undecoded += 1;
      t.first_error ??= e.message;
    }
    if (value !== null && value.finger_id !== undefined && !t.finger_ids.includes(value.finger_id)) {
      t.finger_ids.push(value.finger_id);
    }
    first = first === null || m.logTime < first ? m.logTime : first;
    last = last === null || m.logTime > last ? m.logTime : last;
  }
  for (const t of Object.values(topics)) t.finger_ids.sort((a, b) => a - b);
  return {
    schemas: [...schemas.values()].map((s) => ({
      name: s.name, encoding: s.encoding,
      palm_idl: new TextDecoder().decode(s.data).includes("module palm"),
      parsed_types: readerOf(s).types,
    })),
    channels: [...channels.values()].map((c) => ({
      topic: c.topic, message_encoding: c.messageEncoding, schema: schemas.get(c.schemaId).name,
    })),
    topics,
    first_log_time: first === null ? null : first.toString(),
    last_log_time: last === null ? null : last.toString(),
  };
}

async function open(bytes) {
  const readable = {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  return McapIndexedReader.Initialize({ readable, decompressHandlers });
}

async function dump(bytes) {
  const reader = await open(bytes);
  const ids = [...reader.channelsById.values()].filter((c) => c.topic === topic).map((c) => c.id);
  const lines = [];
  for await (const m of reader.readMessages({ topics: [topic] })) {
    if (ids.includes(m.channelId)) lines.push(createHash("sha1").update(m.data).digest("hex"));
  }
  return lines.join("\n");
}

async function commands(bytes) {
  const reader = await open(bytes);
  const last = new Map();
  for await (const m of reader.readMessages({ topics: ["palm/finger/command"] })) {
    const view = new DataView(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    const key = `${view.getUint32(4, true)},${view.getBigUint64(12, true)}`;
    const data = Buffer.from(m.data);
    data.fill(0, 20, 28);
    last.set(key, data.toString("hex"));
  }
  return [...last].map(([key, hex]) => `${key},${hex}`).join("\n");
}

async function poses(bytes) {
  const reader = await open(bytes);
  const lines = [];
  for await (const m of reader.readMessages({ topics: ["palm/object/state"] })) {
    const o = decode(reader.schemasById, reader.channelsById, m);
    lines.push(`${o.step},${o.x},${o.y},${o.theta}`);
  }
  return lines.join("\n");
}

async function indexed(bytes) {
  const reader = await open(bytes);
  const messages = [];
  for await (const m of reader.readMessages()) messages.push(m);
  const out = summarise(reader.schemasById, reader.channelsById, messages);
  out.reader = "indexed";
  out.statistics_messages = reader.statistics ? Number(reader.statistics.messageCount) : null;
  out.chunks = reader.chunkIndexes.length;
  return out;
}

function stream(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const schemas = new Map();
  const channels = new Map();
  const messages = [];
  let record;
  let complete = false;
  for (;;) {
    try {
      record = reader.nextRecord();
    } catch (e) {
      break;  // a record cut short is where a killed recorder stopped
    }
    if (record === undefined) break;
    if (record.type === "Schema") schemas.set(record.id, record);
    if (record.type === "Channel") channels.set(record.id, record);
    if (record.type === "Message") messages.push(record);
    if (record.type === "Footer") complete = true;
  }
  const out = summarise(schemas, channels, messages);
  out.reader = "stream";
  out.complete = complete;
  return out;
}

try {
  const bytes = new Uint8Array(await readFile(file));
  if (mode === "--dump") {
    console.log(await dump(bytes));
  } else if (mode === "--poses") {
    console.log(await poses(bytes));
  } else if (mode === "--commands") {
    console.log(await commands(bytes));
  } else {
    console.log(JSON.stringify(mode === "--stream" ? stream(bytes) : await indexed(bytes)));
  }
} catch (e) {
  console.error(`check_mcap: ${file}: ${e.message}`);
  process.exit(1);
}

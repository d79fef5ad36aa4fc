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
//
// The JSON: schemas (name, encoding, whether the data holds "module palm"), channels (topic,
// message encoding, schema name), per topic the message count, the finger ids seen (the @key
// finger_id, the first field after the CDR header) and whether every message's CDR header says
// CDR_LE, and the first and last log times.
import { createHash } from "node:crypto";
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress } from "fzstd";

const [file, mode, topic] = process.argv.slice(2);
const decompressHandlers = { zstd: (buffer, size) => decompress(buffer, new Uint8Array(Number(size))) };

function summarise(schemas, channels, messages) {
  const topics = {};
  let first = null;
  let last = null;
  for (const m of messages) {
    const ch = channels.get(m.channelId);
    const t = (topics[ch.topic] ??= { messages: 0, cdr_le: true, finger_ids: [] });
    t.messages += 1;
    if (!(m.data[0] === 0x00 && m.data[1] === 0x01)) t.cdr_le = false;
    const schema = schemas.get(ch.schemaId);
    if (schema.name !== "palm::ObjectState" && schema.name !== "palm::ObjectReference" &&
        schema.name !== "palm::WrenchCommand" && schema.name !== "palm::NodeDiagnostics") {
      const view = new DataView(m.data.buffer, m.data.byteOffset, m.data.byteLength);
      const id = view.getUint32(4, true);
      if (!t.finger_ids.includes(id)) t.finger_ids.push(id);
    }
    first = first === null || m.logTime < first ? m.logTime : first;
    last = last === null || m.logTime > last ? m.logTime : last;
  }
  for (const t of Object.values(topics)) t.finger_ids.sort((a, b) => a - b);
  return {
    schemas: [...schemas.values()].map((s) => ({
      name: s.name, encoding: s.encoding,
      palm_idl: new TextDecoder().decode(s.data).includes("module palm"),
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
  } else {
    console.log(JSON.stringify(mode === "--stream" ? stream(bytes) : await indexed(bytes)));
  }
} catch (e) {
  console.error(`check_mcap: ${file}: ${e.message}`);
  process.exit(1);
}

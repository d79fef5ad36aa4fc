// A Foxglove client that comes late (@foxglove/ws-protocol's FoxgloveClient over Node's WebSocket;
// run with node --experimental-websocket), printing one JSON line of what it saw.
//
//   node --experimental-websocket foxglove_late_client.mjs ws://127.0.0.1:PORT AFTER_S [STATES [LAYOUT]]
//
// It connects, reads serverInfo and the server's time frames, and subscribes only once the time
// has reached AFTER_S seconds: to palm/diagnostics, then palm/finger/descriptor, then
// palm/object/state (three requests, in that order). It decodes every message with the advertised
// omgidl schema and records what came before the first object state (the latched samples), then
// STATES object states (default 50) with their message times, and every time frame. With LAYOUT
// (a Foxglove layout file) it checks the layout against the advertised channels (layout_check.mjs).
import wsProtocol from "@foxglove/ws-protocol";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { readFileSync } from "node:fs";
import { checkLayout } from "./layout_check.mjs";

const { FoxgloveClient } = wsProtocol;
const [url, afterS = "2", wantStates = "50", layoutPath] = process.argv.slice(2);
const afterNs = BigInt(Math.round(Number(afterS) * 1e9));
const out = { times: [], time_frames: 0, subscribed_at: null, before_first_state: { descriptors: [], diagnostics: [] },
              states: [], descriptors_after: 0 };

function finish(code) {
  console.log(JSON.stringify(out, (k, v) => (typeof v === "bigint" ? v.toString() : v)));
  process.exit(code);
}
setTimeout(() => {
  out.timeout = true;
  finish(1);
}, 60000);

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
let channels = null;
const readers = new Map();  // subscription id -> { topic, reader }
let subscribed = false;
client.on("error", (e) => {
  out.error = String(e);
  finish(1);
});
client.on("serverInfo", (info) => {
  out.server = { name: info.name, capabilities: info.capabilities, metadata: info.metadata };
});
client.on("advertise", (cs) => {
  channels = cs;
  if (layoutPath) out.layout = checkLayout(JSON.parse(readFileSync(layoutPath, "utf8")), cs);
});
client.on("status", (s) => {
  (out.statuses ??= []).push({ level: s.level, message: s.message });
});
client.on("time", ({ timestamp }) => {
  out.time_frames += 1;
  if (out.times.length < 2000) out.times.push(timestamp);
  if (!subscribed && channels && timestamp >= afterNs) {
    subscribed = true;
    out.subscribed_at = timestamp;
    for (const topic of ["palm/diagnostics", "palm/finger/descriptor", "palm/object/state"]) {
      const c = channels.find((ch) => ch.topic === topic);
      if (!c) {
        out.error = `${topic} not advertised`;
        finish(1);
      }
      readers.set(client.subscribe(c.id), { topic, reader: new MessageReader(c.schemaName, parseIDL(c.schema)) });
    }
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const r = readers.get(subscriptionId);
  if (!r) return;
  const m = r.reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
  const first = out.states.length === 0;
  if (r.topic === "palm/object/state") {
    out.states.push({ step: m.step, timestamp });
    if (out.states.length >= Number(wantStates)) {
      client.close();
      finish(0);
    }
  } else if (r.topic === "palm/finger/descriptor") {
    if (first) out.before_first_state.descriptors.push({ finger_id: m.finger_id, timestamp });
    else out.descriptors_after += 1;
  } else if (first) {
    out.before_first_state.diagnostics.push(m.node);
  }
});

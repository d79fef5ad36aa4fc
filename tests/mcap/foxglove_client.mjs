// A Foxglove WebSocket client (@foxglove/ws-protocol's FoxgloveClient over Node's WebSocket; run
// with node --experimental-websocket) against palm_foxglove, printing one JSON line of what it saw.
//
//   node --experimental-websocket foxglove_client.mjs ws://127.0.0.1:PORT [STATES] [SCENES]
//
// 1. A connection that offers no subprotocol is refused.
// 2. With foxglove.websocket.v1: serverInfo, then the advertised channels; it sends a request that
//    is not JSON and a subscription to a channel that does not exist (each must be answered with a
//    status error), subscribes to palm/object/state and palm/scene, decodes the object states with
//    the advertised omgidl schema (@foxglove/omgidl-parser, @foxglove/omgidl-serialization) and
//    parses the scenes (foxglove.SceneUpdate JSON), until it has STATES states (default 100) and
//    SCENES scenes (default 20).
// 3. It unsubscribes from the object states, sends one more bad request and, once its status
//    error is back (the server has handled the unsubscribe before it), counts the object states
//    still arriving while 5 more scenes come: none should.
import wsProtocol from "@foxglove/ws-protocol";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

const { FoxgloveClient } = wsProtocol;  // a CommonJS module
const [url, wantStates = "100", wantScenes = "20"] = process.argv.slice(2);
const out = { refused_without_subprotocol: false, statuses: [], states: [], scenes: [], after_unsubscribe: 0 };

function finish(code) {
  console.log(JSON.stringify(out, (k, v) => (typeof v === "bigint" ? Number(v) : v)));
  process.exit(code);
}
setTimeout(() => {
  out.timeout = true;
  finish(1);
}, 40000);

// 1. No subprotocol offered: the handshake fails.
await new Promise((resolve) => {
  const plain = new WebSocket(url);
  plain.onopen = () => {
    plain.close();
    resolve();
  };
  plain.onerror = () => {
    out.refused_without_subprotocol = true;
    resolve();
  };
});

// The object entity and the fingers of a scene.
function summariseScene(scene) {
  const s = { fingers: 0, arrows: 0, workspace_points: [], linkage_points: [], deletions: scene.deletions.length };
  for (const e of scene.entities) {
    const meta = Object.fromEntries(e.metadata.map((m) => [m.key, m.value]));
    if (e.id === "object") {
      s.object = { step: Number(meta.step), x: meta.x, y: meta.y, theta: meta.theta,
                   outline_points: e.lines[0].points.length, centre: e.spheres[0].pose.position };
    } else if (e.id.startsWith("finger/")) {
      s.fingers += 1;
      s.arrows += e.arrows.length;
      for (const l of e.lines) (l.type === 1 ? s.workspace_points : s.linkage_points).push(l.points.length);
    }
  }
  return s;
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
let stateSub = null;
let sceneSub = null;
let reader = null;
let phase = "collect";  // then "unsubscribed" (waiting for the status), then "after"
let scenesAfter = 0;
client.on("error", (e) => {
  out.error = String(e);
  finish(1);
});
client.on("serverInfo", (info) => {
  out.server = { name: info.name, capabilities: info.capabilities };
});
client.on("status", (s) => {
  out.statuses.push({ level: s.level, message: s.message });
  if (phase === "unsubscribed") phase = "after";
});
client.on("advertise", (channels) => {
  out.channels = channels.map((c) => ({ topic: c.topic, encoding: c.encoding, schemaName: c.schemaName,
                                        schemaEncoding: c.schemaEncoding }));
  const state = channels.find((c) => c.topic === "palm/object/state");
  const scene = channels.find((c) => c.topic === "palm/scene");
  if (!state || !scene) {
    out.error = "palm/object/state or palm/scene not advertised";
    finish(1);
  }
  reader = new MessageReader(state.schemaName, parseIDL(state.schema));
  ws.send("{not json");
  client.subscribe(Math.max(...channels.map((c) => c.id)) + 1000);
  stateSub = client.subscribe(state.id);
  sceneSub = client.subscribe(scene.id);
});
client.on("message", ({ subscriptionId, data }) => {
  const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  if (subscriptionId === stateSub) {
    if (phase === "after") {
      out.after_unsubscribe += 1;
      return;
    }
    const o = reader.readMessage(bytes);
    if (phase === "collect") out.states.push({ step: o.step, x: o.x, y: o.y, theta: o.theta });
  } else if (subscriptionId === sceneSub) {
    const scene = summariseScene(JSON.parse(new TextDecoder().decode(bytes)));
    if (phase === "collect") out.scenes.push(scene);
    if (phase === "after" && ++scenesAfter >= 5) {
      client.close();
      finish(0);
    }
  }
  if (phase === "collect" && out.states.length >= Number(wantStates) && out.scenes.length >= Number(wantScenes)) {
    phase = "unsubscribed";
    client.unsubscribe(stateSub);
    ws.send("[]");  // not a request: its status error comes back after the unsubscribe is done
  }
});

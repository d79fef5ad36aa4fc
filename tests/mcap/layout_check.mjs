// Checks a Foxglove layout (deploy/foxglove/palm_layout.json) against the channels a server
// advertised: the layout tree and the panels' configurations name each other, every panel is of a
// kind Foxglove has, every topic a panel shows is advertised, and every message path
// (topic{field==N}.field[i].field) resolves in the channel's omgidl schema (parsed with
// @foxglove/omgidl-parser, as Foxglove does): the fields exist, a filter compares a field,
// an index is within its array, the path ends on a number.
import { parseIDL } from "@foxglove/omgidl-parser";

const PANELS = new Set(["3D", "Plot", "StateTransitions", "RawMessages", "Table", "Indicator", "Gauge"]);
const NUMERIC = new Set(["int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
                         "float64", "bool", "boolean"]);

function leaves(node, out) {
  if (typeof node === "string") out.push(node);
  else if (node && typeof node === "object") {
    leaves(node.first, out);
    leaves(node.second, out);
  }
  return out;
}

// "palm/finger/state{finger_id==0}.force[1]" -> { topic, filters: [[field, value]], parts: ["force", 1] }
function parsePath(path) {
  const m = /^([A-Za-z0-9_/]+)((?:\{[A-Za-z0-9_]+==-?[0-9]+\})*)((?:\.[A-Za-z0-9_]+(?:\[[0-9]+\])?)+)$/.exec(path);
  if (!m) return null;
  const filters = [...m[2].matchAll(/\{([A-Za-z0-9_]+)==(-?[0-9]+)\}/g)].map((f) => [f[1], Number(f[2])]);
  const parts = [];
  for (const p of m[3].matchAll(/\.([A-Za-z0-9_]+)(?:\[([0-9]+)\])?/g)) {
    parts.push(p[1]);
    if (p[2] !== undefined) parts.push(Number(p[2]));
  }
  return { topic: m[1], filters, parts };
}

export function checkLayout(layout, channels) {
  const errors = [];
  const byTopic = new Map(channels.map((c) => [c.topic, c]));
  const ids = Object.keys(layout.configById ?? {});
  const inTree = leaves(layout.layout, []);
  for (const id of inTree) if (!ids.includes(id)) errors.push(`the layout tree names ${id}, which has no configuration`);
  for (const id of ids) if (!inTree.includes(id)) errors.push(`panel ${id} is configured but not in the layout tree`);
  const defsOf = new Map();
  const definitions = (channel) => {
    if (!defsOf.has(channel.topic)) {
      defsOf.set(channel.topic, new Map(parseIDL(channel.schema).map((d) => [d.name, d])));
    }
    return defsOf.get(channel.topic);
  };
  let paths = 0;
  const topics = new Set();
  for (const id of ids) {
    const kind = id.split("!")[0];
    if (!PANELS.has(kind)) errors.push(`panel ${id}: no Foxglove panel of kind ${kind}`);
    const config = layout.configById[id];
    for (const topic of Object.keys(config.topics ?? {})) {
      topics.add(topic);
      if (!byTopic.has(topic)) errors.push(`panel ${id}: topic ${topic} is not advertised`);
    }
    for (const { value } of config.paths ?? []) {
      paths += 1;
      const p = parsePath(value);
      if (!p) {
        errors.push(`panel ${id}: cannot read the path ${value}`);
        continue;
      }
      topics.add(p.topic);
      const channel = byTopic.get(p.topic);
      if (!channel || channel.schemaEncoding !== "omgidl") {
        errors.push(`panel ${id}: ${value}: topic ${p.topic} is not advertised with an omgidl schema`);
        continue;
      }
      const defs = definitions(channel);
      const root = defs.get(channel.schemaName);
      const field = (struct, name) => struct?.definitions?.find((f) => f.name === name && !f.isConstant);
      for (const [name] of p.filters) {
        const f = field(root, name);
        if (!f || !NUMERIC.has(f.type) || f.isArray) errors.push(`panel ${id}: ${value}: no number field ${name} to filter on`);
      }
      let at = { struct: root, field: null };
      for (const part of p.parts) {
        if (typeof part === "number") {
          const n = at.field?.arrayLengths?.[0];
          if (!at.field?.isArray || (n !== undefined && part >= n)) {
            errors.push(`panel ${id}: ${value}: index ${part} outside ${at.field?.name}`);
          }
          at = { struct: at.field?.isComplex ? defs.get(at.field.type) : null, field: { ...at.field, isArray: false } };
          continue;
        }
        const f = field(at.struct, part);
        if (!f) {
          errors.push(`panel ${id}: ${value}: no field ${part}`);
          at = { struct: null, field: null };
          break;
        }
        at = { struct: f.isComplex ? defs.get(f.type) : null, field: f };
      }
      if (at.field && (at.field.isArray || !NUMERIC.has(at.field.type))) {
        errors.push(`panel ${id}: ${value}: ends on ${at.field.type}${at.field.isArray ? "[]" : ""}, not a number`);
      }
    }
  }
  return { panels: ids.length, paths, topics: [...topics].sort(), errors };
}

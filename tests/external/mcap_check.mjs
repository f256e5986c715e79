// Recordings read by the official MCAP readers (npm @mcap/core, @mcap/nodejs, @mcap/support) and
// decoded by Foxglove's OMG IDL deserializer (@foxglove/omgidl-serialization), as Foxglove Studio
// does. For each run directory given (DIR/run.mcap next to DIR/telemetry.csv):
//   - McapIndexedReader opens it through the summary (chunk indexes, statistics) and reads every
//     message with validateCrcs; McapStreamReader reads it front to back with validateCrcs
//     (chunk CRCs, data section CRC) and must see the same messages;
//   - the Statistics record agrees with the messages counted, per channel and in total;
//   - every channel: schema encoding omgidl, message encoding cdr, its schema's IDL parses and
//     every message decodes to its type;
//   - PlantState, Reference and Disturbance: one message per telemetry.csv row (step), in order;
//     Command and Telemetry: one per row and hot variant;
//   - the decoded fields equal the CSV's values, bit for bit (the CSV prints round-trip exact
//     numbers): the state, the applied variant's Telemetry, the disturbance at t_k.
// Usage: node mcap_check.mjs DIR... Exit 0 ok, 1 a finding (each printed), 2 bad usage.
import { open, readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";

const dirs = process.argv.slice(2);
if (dirs.length === 0) {
  console.error("usage: node mcap_check.mjs RUN_DIR...");
  process.exit(2);
}
const decompressHandlers = await loadDecompressHandlers();
const findings = [];
const find = (dir, what) => findings.push(`${dir}/run.mcap: ${what}`);

function readCsv(text) {
  const lines = text.trim().split("\n");
  const header = lines[0].split(",");
  return lines.slice(1).map((line) => {
    const cells = line.split(",");
    const row = {};
    header.forEach((h, i) => { row[h] = cells[i]; });
    return row;
  });
}

const same = (a, b) => Object.is(a, b) || (a === 0 && b === 0 && Object.is(1 / a, 1 / b));

async function check(dir) {
  const rows = readCsv(await readFile(`${dir}/telemetry.csv`, "utf8"));
  const handle = await open(`${dir}/run.mcap`, "r");
  const decoded = new Map();  // topic -> [message]
  let indexedCount = 0;
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle), decompressHandlers });
    if (!reader.statistics) { find(dir, "no Statistics record"); return; }
    if (reader.chunkIndexes.length === 0) find(dir, "no Chunk Index records");
    const decoders = new Map();
    for (const [id, ch] of reader.channelsById) {
      const schema = reader.schemasById.get(ch.schemaId);
      if (!schema) { find(dir, `channel ${ch.topic} has no schema`); continue; }
      if (schema.encoding !== "omgidl") find(dir, `${ch.topic}: schema encoding ${schema.encoding}`);
      if (ch.messageEncoding !== "cdr") find(dir, `${ch.topic}: message encoding ${ch.messageEncoding}`);
      const defs = parseIDL(new TextDecoder().decode(schema.data));
      decoders.set(id, new MessageReader(schema.name, defs));
      decoded.set(ch.topic, []);
    }
    const counts = new Map();
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      ++indexedCount;
      counts.set(m.channelId, (counts.get(m.channelId) ?? 0n) + 1n);
      const ch = reader.channelsById.get(m.channelId);
      decoded.get(ch.topic).push({ ...decoders.get(m.channelId).readMessage(m.data),
                                   _log: m.logTime, _seq: m.sequence });
    }
    const st = reader.statistics;
    if (st.messageCount !== BigInt(indexedCount)) {
      find(dir, `Statistics.messageCount ${st.messageCount}, read ${indexedCount}`);
    }
    for (const [id, n] of st.channelMessageCounts) {
      if ((counts.get(id) ?? 0n) !== n) find(dir, `channel ${id}: statistics ${n}, read ${counts.get(id)}`);
    }
    if (st.chunkCount !== reader.chunkIndexes.length) find(dir, "chunk count != chunk indexes");
  } finally {
    await handle.close();
  }

  // Front to back, every CRC (chunks and the data section).
  const stream = new McapStreamReader({ validateCrcs: true, decompressHandlers });
  stream.append(await readFile(`${dir}/run.mcap`));
  let streamed = 0;
  let sawFooter = false;
  for (let rec; (rec = stream.nextRecord()) !== undefined;) {
    if (rec.type === "Message") ++streamed;
    if (rec.type === "Footer") sawFooter = true;
  }
  if (!stream.done()) find(dir, "stream reader: not done at the end of the file");
  if (!sawFooter) find(dir, "stream reader: no Footer");
  if (streamed !== indexedCount) find(dir, `stream reader read ${streamed}, indexed ${indexedCount}`);

  // Against telemetry.csv.
  const steps = rows.length;
  const topic = (name) => decoded.get(`quadsmc_${name}`) ?? [];
  for (const name of ["PlantState", "Reference", "Disturbance"]) {
    if (topic(name).length !== steps) find(dir, `${name}: ${topic(name).length} messages, ${steps} steps`);
  }
  const variants = topic("Command").length / steps;
  if (!Number.isInteger(variants) || variants < 1 || topic("Telemetry").length !== topic("Command").length) {
    find(dir, `Command ${topic("Command").length} / Telemetry ${topic("Telemetry").length} messages for ${steps} steps`);
  }
  const telemetryOf = new Map();  // "tick/variant" -> Telemetry
  for (const t of topic("Telemetry")) telemetryOf.set(`${t.tick}/${t.variant}`, t);
  const stateFields = ["x", "y", "z", "vx", "vy", "vz", "theta", "theta_rate", "psi", "psi_rate"];
  const telemetryFields = ["x0", "x1", "x2", "z1", "s1", "s2", "s2dot", "alpha1", "u0", "u1", "u1_bar",
    "u1_tilde", "nu", "sigma_max", "delta1_hat", "delta2_hat", "d2", ["yaw_rate_cmd", "yaw_rate"],
    "tau1", "tau3", "tau4", "phase"];
  const windFields = [["tau_d1", "tau_d1"], ["tau_d3", "tau_d3"], ["tau_d4", "tau_d4"],
    ["wind_x", "fx"], ["wind_y", "fy"], ["wind_z", "fz"]];
  let compared = 0;
  let reported = 0;
  const expect = (k, what, csv, got) => {
    ++compared;
    if (!same(Number(csv), Number(got)) && reported++ < 10) find(dir, `step ${k} ${what}: csv ${csv}, mcap ${got}`);
  };
  rows.forEach((row, i) => {
    const k = Number(row.step);
    const ps = topic("PlantState")[i];
    const dist = topic("Disturbance")[i];
    if (!ps || Number(ps.tick) !== k || !dist || Number(dist.tick) !== k) {
      if (reported++ < 10) find(dir, `row ${i}: PlantState/Disturbance of step ${k} not at position ${i}`);
      return;
    }
    expect(k, "PlantState.t", row.t, ps.t);
    for (const f of stateFields) expect(k, `PlantState.${f}`, row[f], ps[f]);
    for (const [c, f] of windFields) expect(k, `Disturbance.start.${f}`, row[c], dist.start[f]);
    const tel = telemetryOf.get(`${k}/${row.variant}`);
    if (!tel) { if (reported++ < 10) find(dir, `step ${k}: no Telemetry of variant ${row.variant}`); return; }
    for (const f of telemetryFields) {
      const [c, m] = Array.isArray(f) ? f : [f, f];
      expect(k, `Telemetry.${m}`, row[c], tel[m]);
    }
    if (Number(topic("Reference")[i].tick) !== k) find(dir, `Reference ${i} is not step ${k}`);
  });
  // Sequence numbers: 1, 2, ... per channel (a gap would show a lost sample).
  for (const [name, list] of decoded) {
    list.forEach((m, i) => { if (m._seq !== i + 1 && reported++ < 10) find(dir, `${name}: message ${i} has sequence ${m._seq}`); });
  }
  console.log(`${dir}/run.mcap: ${indexedCount} messages on ${decoded.size} channels, ${steps} steps, ` +
              `${compared} fields equal to telemetry.csv, CRCs validated`);
}

for (const dir of dirs) {
  try {
    await check(dir);
  } catch (e) {
    find(dir, `${e.stack ?? e}`);
  }
}
for (const f of findings) console.error(`FINDING: ${f}`);
process.exit(findings.length === 0 ? 0 : 1);

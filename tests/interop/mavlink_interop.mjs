// Independent MAVLink 2 peer for meshsense's mavlink_interop tests, built on the npm package
// node-mavlink (ArduPilot/node-mavlink). Field names are the MAVLink XML names (snake_case).
//
//   node mavlink_interop.mjs decode FRAMES.hex OUT.json
//       Splits and CRC-checks the frames (hex text, whitespace-separated) with node-mavlink and
//       writes {"crc_errors": n, "packets": [{msgid, name, sysid, compid, seq, len, crc_extra,
//       fields: {...}}]}.
//   node mavlink_interop.mjs encode SPEC.json OUT.hex
//       SPEC: {"sysid": n, "compid": n, "messages": [{"name": "HEARTBEAT", "seq": n,
//       "fields": {...}}]}; writes one frame per line as hex, serialized by node-mavlink.
//   node mavlink_interop.mjs info OUT.json
//       Writes node-mavlink's CRC_EXTRA, payload length and field layout of every message
//       meshsense uses.
import { readFileSync, writeFileSync } from 'node:fs';
import { Readable } from 'node:stream';
import {
  MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} from 'node-mavlink';

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const NAMES = ['HEARTBEAT', 'ATTITUDE', 'LOCAL_POSITION_NED', 'GLOBAL_POSITION_INT', 'VFR_HUD',
  'COMMAND_LONG', 'COMMAND_ACK', 'SET_ATTITUDE_TARGET'];
const BY_NAME = Object.fromEntries(Object.values(REGISTRY).map((c) => [c.MSG_NAME, c]));

function plain(v) {
  if (typeof v === 'bigint') return Number(v);
  if (Array.isArray(v)) return v.map(plain);
  return v;
}

function toSource(clazz, data) {
  const out = {};
  for (const f of clazz.FIELDS) out[f.source] = plain(data[f.name]);
  return out;
}

async function decode(inPath, outPath) {
  const hex = readFileSync(inPath, 'utf8').replace(/#.*$/gm, '').split(/\s+/).filter(Boolean);
  const bytes = Buffer.from(hex.map((h) => parseInt(h, 16)));
  let crcErrors = 0;
  const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => { crcErrors += 1; } });
  const reader = Readable.from([bytes]).pipe(splitter).pipe(new MavLinkPacketParser());
  const packets = [];
  for await (const packet of reader) {
    const clazz = REGISTRY[packet.header.msgid];
    const entry = {
      msgid: packet.header.msgid,
      sysid: packet.header.sysid,
      compid: packet.header.compid,
      seq: packet.header.seq,
      len: packet.header.payloadLength,
      name: clazz ? clazz.MSG_NAME : null,
      crc_extra: clazz ? clazz.MAGIC_NUMBER : null,
    };
    if (clazz) entry.fields = toSource(clazz, packet.protocol.data(packet.payload, clazz));
    packets.push(entry);
  }
  writeFileSync(outPath, JSON.stringify({ crc_errors: crcErrors, packets }));
}

function encode(specPath, outPath) {
  const spec = JSON.parse(readFileSync(specPath, 'utf8'));
  const protocol = new MavLinkProtocolV2(spec.sysid, spec.compid);
  const lines = [];
  for (const m of spec.messages) {
    const clazz = BY_NAME[m.name];
    if (!clazz) throw new Error(`node-mavlink has no message ${m.name}`);
    const data = new clazz();
    for (const f of clazz.FIELDS) {
      if (f.source in m.fields) data[f.name] = m.fields[f.source];
    }
    lines.push(protocol.serialize(data, m.seq).toString('hex'));
  }
  writeFileSync(outPath, `${lines.join('\n')}\n`);
}

function info(outPath) {
  const out = {};
  for (const name of NAMES) {
    const c = BY_NAME[name];
    out[name] = {
      msgid: c.MSG_ID,
      crc_extra: c.MAGIC_NUMBER,
      len: c.PAYLOAD_LENGTH,
      fields: c.FIELDS.map((f) => ({
        name: f.source, offset: f.offset, type: f.type, extension: f.extension,
      })),
    };
  }
  writeFileSync(outPath, JSON.stringify(out));
}

const [mode, a, b] = process.argv.slice(2);
if (mode === 'decode') await decode(a, b);
else if (mode === 'encode') encode(a, b);
else if (mode === 'info') info(a);
else {
  console.error('usage: mavlink_interop.mjs decode|encode|info ...');
  process.exit(2);
}

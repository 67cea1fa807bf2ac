// Independent MCAP reader for meshsense's mcap_interop test: the npm packages Foxglove's own apps
// read MCAP with (@mcap/core, @mcap/nodejs, @mcap/support for zstd/lz4) and decode OMG IDL CDR
// with (@foxglove/omgidl-parser, @foxglove/omgidl-serialization).
//
//   node mcap_interop.mjs decode FILE.mcap OUT.json
//       Reads FILE twice, record by record with McapStreamReader (every chunk's CRC checked) and
//       through the summary with McapIndexedReader (summary CRC, chunk and message indexes), checks
//       the data section CRC with node:zlib, decodes every message from the schema embedded in the
//       file and writes {"records": {opcode name: count}, "statistics": {...}, "channels": [...],
//       "indexed_messages": n, "data_crc_ok": bool, "messages": [{topic, partition, schema,
//       sequence, log_time, publish_time, fields}]}. 64-bit integers are written as strings.
//       Exits non-zero (with the reason on stderr) on any error.
import { open, readFile, writeFile } from 'node:fs/promises';
import { crc32 } from 'node:zlib';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import { FileHandleReadable } from '@mcap/nodejs';
import { loadDecompressHandlers } from '@mcap/support';
import { parseIDL } from '@foxglove/omgidl-parser';
import { MessageReader } from '@foxglove/omgidl-serialization';

function plain(v) {
  if (typeof v === 'bigint') return v.toString();
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (v && typeof v === 'object') {
    return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, plain(x)]));
  }
  return v;
}

async function decode(path, outPath) {
  const decompressHandlers = await loadDecompressHandlers();
  const bytes = await readFile(path);

  // 1. Streaming, every record.
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  const records = {};
  const channels = new Map();
  const schemas = new Map();
  const readers = new Map();
  const messages = [];
  let dataEndCrc;
  for (let rec; (rec = stream.nextRecord()) !== undefined;) {
    records[rec.type] = (records[rec.type] ?? 0) + 1;
    if (rec.type === 'Schema') schemas.set(rec.id, rec);
    if (rec.type === 'Channel') channels.set(rec.id, rec);
    if (rec.type === 'DataEnd') dataEndCrc = rec.dataSectionCrc;
    if (rec.type === 'Message') {
      const channel = channels.get(rec.channelId);
      const schema = schemas.get(channel.schemaId);
      if (!readers.has(schema.id)) {
        if (schema.encoding !== 'omgidl') throw new Error(`schema encoding ${schema.encoding}`);
        const idl = new TextDecoder().decode(schema.data);
        readers.set(schema.id, new MessageReader(schema.name, parseIDL(idl)));
      }
      if (channel.messageEncoding !== 'cdr') throw new Error(`encoding ${channel.messageEncoding}`);
      messages.push({
        topic: channel.topic,
        partition: channel.metadata.get('partition') ?? '',
        schema: schema.name,
        sequence: rec.sequence,
        log_time: rec.logTime.toString(),
        publish_time: rec.publishTime.toString(),
        fields: plain(readers.get(schema.id).readMessage(rec.data)),
      });
    }
  }
  if (!stream.done()) throw new Error('McapStreamReader: file incomplete');

  // Data section CRC: every byte before the Data End record, found by walking top-level records.
  let pos = 8;
  let dataCrcOk = false;
  while (pos + 9 <= bytes.length) {
    const op = bytes[pos];
    const len = Number(bytes.readBigUInt64LE(pos + 1));
    if (op === 0x0f) {
      dataCrcOk = dataEndCrc === 0 || crc32(bytes.subarray(0, pos)) === dataEndCrc;
      break;
    }
    pos += 9 + len;
  }

  // 2. Indexed, through the summary.
  const fh = await open(path, 'r');
  let indexed = 0;
  let summary;
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(fh), decompressHandlers,
    });
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      if (!reader.channelsById.has(m.channelId)) throw new Error('indexed: unknown channel');
      indexed += 1;
    }
    const s = reader.statistics;
    summary = {
      statistics: s && plain({
        message_count: s.messageCount,
        schema_count: s.schemaCount,
        channel_count: s.channelCount,
        chunk_count: s.chunkCount,
        message_start_time: s.messageStartTime,
        message_end_time: s.messageEndTime,
      }),
      chunk_indexes: reader.chunkIndexes.length,
      summary_offsets: [...reader.summaryOffsetsByOpcode.keys()],
      channels: [...reader.channelsById.values()].map((c) => ({
        id: c.id, topic: c.topic, message_encoding: c.messageEncoding,
        schema: reader.schemasById.get(c.schemaId)?.name ?? '',
        schema_encoding: reader.schemasById.get(c.schemaId)?.encoding ?? '',
        metadata: Object.fromEntries(c.metadata),
      })),
      profile: reader.header.profile,
      library: reader.header.library,
    };
  } finally {
    await fh.close();
  }
  await writeFile(outPath, JSON.stringify({
    records, ...summary, indexed_messages: indexed, data_crc_ok: dataCrcOk, messages,
  }));
}

const [cmd, ...args] = process.argv.slice(2);
try {
  if (cmd === 'decode' && args.length === 2) await decode(args[0], args[1]);
  else throw new Error('usage: mcap_interop.mjs decode FILE.mcap OUT.json');
} catch (e) {
  process.stderr.write(`mcap_interop: ${e.stack ?? e}\n`);
  process.exit(1);
}

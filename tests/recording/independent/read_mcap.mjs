// An independent reader of neuroservo recordings: Foxglove's @mcap/core (McapStreamReader with CRC
// validation; lz4 and zstd from Foxglove's wasm builds) and its OMG IDL parser and CDR decoder,
// with nothing of ours. Decodes every message of every channel with the channel's schema alone (a
// channel without a schema, MCAP schema id 0, is read and counted, not decoded) and prints, as JSON: whether the file ended with its footer, and per topic the message count, the
// schema name, the header step of each message and the last message decoded.
//   node read_mcap.mjs FILE.mcap
// Exit status 0 when every record read and every message decoded; 1 with the error otherwise.
import { McapStreamReader } from "@mcap/core";
import omgidlParser from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import lz4 from "@foxglove/wasm-lz4";
import zstd from "@foxglove/wasm-zstd";
import fs from "node:fs";

const { parseIDL } = omgidlParser;

async function main(path) {
  await lz4.isLoaded;
  await zstd.isLoaded;
  const decompressHandlers = {
    lz4: (buffer, size) => new Uint8Array(lz4(buffer, Number(size))),
    zstd: (buffer, size) => new Uint8Array(zstd.decompress(buffer, Number(size))),
  };
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(fs.readFileSync(path));
  const readers = new Map(); // schema id -> MessageReader
  const schemas = new Map();
  const channels = new Map();
  const topics = {};
  let footer = false;
  for (let record; (record = stream.nextRecord()); ) {
    switch (record.type) {
      case "Schema": {
        if (record.encoding !== "omgidl") throw new Error(`schema ${record.name}: encoding ${record.encoding}`);
        const text = new TextDecoder().decode(record.data);
        readers.set(record.id, new MessageReader(record.name, parseIDL(text)));
        schemas.set(record.id, record.name);
        break;
      }
      case "Channel":
        if (record.messageEncoding !== "cdr") throw new Error(`channel ${record.topic}: ${record.messageEncoding}`);
        channels.set(record.id, record);
        topics[record.topic] ??= { count: 0, schema: schemas.get(record.schemaId), steps: [] };
        break;
      case "Message": {
        const channel = channels.get(record.channelId);
        if (!channel) throw new Error(`message on unknown channel ${record.channelId}`);
        const t = topics[channel.topic];
        if (channel.schemaId === 0) {
          // No schema (record --all of a type outside idl/): read and CRC-checked, not decodable.
          t.count += 1;
          t.undecoded = true;
          break;
        }
        const reader = readers.get(channel.schemaId);
        if (!reader) throw new Error(`channel ${channel.topic}: schema ${channel.schemaId} not defined`);
        const message = reader.readMessage(record.data);
        t.count += 1;
        t.steps.push(Number(message.header.step));
        t.last = message;
        break;
      }
      case "Footer":
        footer = true;
        break;
    }
  }
  // A file without footer (a killed recorder) ends where its last complete record ends.
  // The last decoded message of each topic goes along: bigints as numbers, typed arrays as arrays.
  const plain = (_key, v) =>
    typeof v === "bigint" ? Number(v) : ArrayBuffer.isView(v) ? Array.from(v) : v;
  process.stdout.write(JSON.stringify({ closed: footer && stream.done(), topics }, plain) + "\n");
}

main(process.argv[2]).catch((e) => {
  process.stderr.write(`read_mcap: ${e.stack ?? e}\n`);
  process.exit(1);
});

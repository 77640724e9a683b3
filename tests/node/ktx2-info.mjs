// Reads a KTX2 file with ktx-parse (an independent reader) and prints what
// it holds, a "name value" line each, for the CLI tests:
//   node ktx2-info.mjs FILE              header, levels, DFD, key/values
//   node ktx2-info.mjs FILE L F OUT      also writes level L, face F's bytes to OUT
// "rewritten" says whether ktx-parse's own writer gives back the same bytes.
import { readFileSync, writeFileSync } from 'node:fs';
import { read, write } from 'ktx-parse';

const [file, level, face, out] = process.argv.slice(2);
const bytes = new Uint8Array(readFileSync(file));
const c = read(bytes);
const dfd = c.dataFormatDescriptor[0];
const keys = {};
for (const [k, v] of Object.entries(c.keyValue))
  keys[k] = typeof v === 'string' ? v : new TextDecoder().decode(v).replace(/\0$/, '');
const rewritten = Buffer.from(write(c, { keepWriter: true })).equals(Buffer.from(bytes));
// One "name value" line each, for grep in the shell tests.
const lines = {
  vkFormat: c.vkFormat, typeSize: c.typeSize,
  width: c.pixelWidth, height: c.pixelHeight, depth: c.pixelDepth,
  layers: c.layerCount, faces: c.faceCount, levels: c.levels.length,
  supercompression: c.supercompressionScheme,
  levelBytes: c.levels.map((l) => l.levelData.byteLength).join(','),
  colorModel: dfd.colorModel, colorPrimaries: dfd.colorPrimaries,
  transferFunction: dfd.transferFunction, flags: dfd.flags,
  texelBlockDimension: dfd.texelBlockDimension.join(','),
  bytesPlane0: dfd.bytesPlane[0],
  samples: dfd.samples.map((s) =>
    [s.bitOffset, s.bitLength, s.channelType, s.sampleLower, s.sampleUpper].join(':')).join(' '),
  rewritten,
};
for (const [k, v] of Object.entries(keys)) lines[k] = v;
for (const [k, v] of Object.entries(lines)) console.log(`${k} ${v}`);
if (out) {
  const data = c.levels[Number(level)].levelData;
  const n = data.byteLength / c.faceCount;
  writeFileSync(out, data.subarray(Number(face) * n, (Number(face) + 1) * n));
}

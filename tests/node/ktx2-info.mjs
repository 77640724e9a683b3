// Reads a KTX2 file with ktx-parse (an independent reader) and prints what
// it holds as JSON, for the CLI tests:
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
console.log(JSON.stringify({
  vkFormat: c.vkFormat, typeSize: c.typeSize,
  width: c.pixelWidth, height: c.pixelHeight, depth: c.pixelDepth,
  layers: c.layerCount, faces: c.faceCount, levelCount: c.levels.length,
  supercompression: c.supercompressionScheme,
  levelBytes: c.levels.map((l) => l.levelData.byteLength),
  colorModel: dfd.colorModel, colorPrimaries: dfd.colorPrimaries,
  transferFunction: dfd.transferFunction, flags: dfd.flags,
  texelBlockDimension: dfd.texelBlockDimension, bytesPlane: dfd.bytesPlane,
  samples: dfd.samples.map((s) => ({
    bitOffset: s.bitOffset, bitLength: s.bitLength, channelType: s.channelType,
    lower: s.sampleLower, upper: s.sampleUpper,
  })),
  keys, rewritten,
}));
if (out) {
  const data = c.levels[Number(level)].levelData;
  const n = data.byteLength / c.faceCount;
  writeFileSync(out, data.subarray(Number(face) * n, (Number(face) + 1) * n));
}

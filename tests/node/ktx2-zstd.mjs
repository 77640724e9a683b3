// A Zstandard-supercompressed KTX2 against the same texture written without
// it, through three.js's own decoders (npm three):
//   node ktx2-zstd.mjs Z.ktx2 PLAIN.ktx2
// Every level of Z, decompressed by three.js's ZSTDDecoder (the one its
// KTX2Loader uses), must be PLAIN's level byte for byte, with the same
// header and key/values; for the formats KTX2Loader takes without a
// transcoder (rgba16f, rgba32f, rgba8 ...) its loaded mipmaps must equal
// PLAIN's. Prints "levels N equal[, KTX2Loader too]"; exits 1 otherwise.
import { readFileSync } from 'node:fs';
import { read } from 'ktx-parse';
import { ZSTDDecoder } from 'three/examples/jsm/libs/zstddec.module.js';
import { KTX2Loader } from 'three/examples/jsm/loaders/KTX2Loader.js';

const [zFile, plainFile] = process.argv.slice(2);
const die = (what) => { console.error(`ktx2-zstd: ${zFile}: ${what}`); process.exit(1); };
const zBytes = readFileSync(zFile), plainBytes = readFileSync(plainFile);
const z = read(new Uint8Array(zBytes)), plain = read(new Uint8Array(plainBytes));
if (z.supercompressionScheme !== 2) die(`supercompression ${z.supercompressionScheme}, not 2`);
if (plain.supercompressionScheme !== 0) die(`${plainFile} is supercompressed`);
for (const k of ['vkFormat', 'pixelWidth', 'pixelHeight', 'faceCount', 'layerCount'])
  if (z[k] !== plain[k]) die(`${k} ${z[k]} against ${plain[k]}`);
if (z.levels.length !== plain.levels.length) die(`${z.levels.length} levels, not ${plain.levels.length}`);
if (JSON.stringify(z.keyValue) !== JSON.stringify(plain.keyValue)) die('other key/values');
const zstd = new ZSTDDecoder();
await zstd.init();
z.levels.forEach((level, l) => {
  const want = plain.levels[l].levelData;
  if (level.uncompressedByteLength !== want.byteLength)
    die(`level ${l} claims ${level.uncompressedByteLength} bytes, not ${want.byteLength}`);
  const got = zstd.decode(level.levelData, level.uncompressedByteLength);
  if (!Buffer.from(got).equals(Buffer.from(want))) die(`level ${l} decompresses to other bytes`);
});
let loader = '';
const buffer = (b) => b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength);
const zTex = await new KTX2Loader()._createTexture(buffer(zBytes)).catch(() => null);
if (zTex) {
  const pTex = await new KTX2Loader()._createTexture(buffer(plainBytes));
  zTex.mipmaps.forEach((m, l) => {
    const a = Buffer.from(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    const p = pTex.mipmaps[l].data;
    if (!a.equals(Buffer.from(p.buffer, p.byteOffset, p.byteLength))) die(`KTX2Loader's level ${l} differs`);
  });
  loader = ', KTX2Loader too';
}
console.log(`levels ${z.levels.length} equal${loader}`);

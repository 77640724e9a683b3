// Reads a KTX 1.1 file by the Khronos KTX 1 specification (written here
// from it, not from texkit's writer) and prints what it holds, a
// "name value" line each:
//   node ktx1-info.mjs FILE              header, key/values, level sizes
//   node ktx1-info.mjs FILE L F OUT      also level L, face F's texels as
//                                        float32 RGBA (R11F_G11F_B10F,
//                                        RGBA16F and RGBA32F decoded)
//   node ktx1-info.mjs FILE L F OUT raw  its bytes as they are
// It fails on a file the specification does not allow: a wrong identifier
// or endianness, key/values or levels past the end, imageSize other than
// one face's bytes for a cube map, or bytes left over.
import { readFileSync, writeFileSync } from 'node:fs';

const [file, level, face, out, raw] = process.argv.slice(2);
const b = readFileSync(file);
const die = (what) => { console.error(`ktx1-info: ${file}: ${what}`); process.exit(1); };
const id = [0xAB, 0x4B, 0x54, 0x58, 0x20, 0x31, 0x31, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A];
if (b.length < 64 || id.some((v, i) => b[i] !== v)) die('no KTX 1.1 identifier');
if (b.readUInt32LE(12) !== 0x04030201) die('not little-endian');
const names = ['glType', 'glTypeSize', 'glFormat', 'glInternalFormat', 'glBaseInternalFormat',
               'width', 'height', 'depth', 'arrayElements', 'faces', 'levels', 'kvBytes'];
const h = {};
names.forEach((n, i) => { h[n] = b.readUInt32LE(16 + 4 * i); });
const lines = {};
for (const n of names) lines[n] = n.startsWith('gl') && n !== 'glTypeSize' ? '0x' + h[n].toString(16) : h[n];
let at = 64;
const kvEnd = at + h.kvBytes;
if (kvEnd > b.length) die('key/values past the end');
while (at < kvEnd) {
  const n = b.readUInt32LE(at), kv = b.subarray(at + 4, at + 4 + n), zero = kv.indexOf(0);
  if (zero < 0 || at + 4 + n > kvEnd) die('a key/value without its key');
  lines[kv.subarray(0, zero).toString('utf8')] =
    JSON.stringify(kv.subarray(zero + 1).toString('utf8').replace(/\0$/, ''));
  at += 4 + n + ((4 - (n % 4)) % 4);
}
const faces = h.faces, levels = Math.max(1, h.levels), sizes = [], data = [];
for (let l = 0; l < levels; ++l) {
  if (at + 4 > b.length) die(`level ${l} past the end`);
  const size = b.readUInt32LE(at);
  at += 4;
  const facesOf = [];
  for (let f = 0; f < faces; ++f) {
    if (at + size > b.length) die(`level ${l} face ${f} past the end`);
    facesOf.push(b.subarray(at, at + size));
    at += size + ((4 - (size % 4)) % 4);
  }
  sizes.push(size);
  data.push(facesOf);
}
if (at !== b.length) die(`${b.length - at} bytes after the last level`);
lines.imageSizes = sizes.join(',');
for (const [k, v] of Object.entries(lines)) console.log(`${k} ${v}`);
if (out && raw === 'raw') {
  writeFileSync(out, data[Number(level)][Number(face)]);
} else if (out) {
  const bytes = data[Number(level)][Number(face)];
  const w = Math.max(1, h.width >> Number(level)), hh = Math.max(1, h.height >> Number(level));
  const px = new Float32Array(w * hh * 4);
  // An unsigned float of `e` exponent and `m` mantissa bits (bias 15).
  const ufloat = (v, m) => {
    const e = v >> m, f = v & ((1 << m) - 1);
    if (e === 0) return f / (1 << m) * 2 ** -14;
    if (e === 31) return f ? NaN : Infinity;
    return (1 + f / (1 << m)) * 2 ** (e - 15);
  };
  const half = (v) => (v & 0x8000 ? -1 : 1) * ufloat(v & 0x7FFF, 10);
  for (let i = 0; i < w * hh; ++i) {
    if (h.glInternalFormat === 0x8C3A) {
      const v = bytes.readUInt32LE(4 * i);
      px.set([ufloat(v & 0x7FF, 6), ufloat((v >> 11) & 0x7FF, 6), ufloat(v >>> 22, 5), 1], 4 * i);
    } else if (h.glInternalFormat === 0x881A) {
      for (let k = 0; k < 4; ++k) px[4 * i + k] = half(bytes.readUInt16LE(8 * i + 2 * k));
    } else if (h.glInternalFormat === 0x8814) {
      for (let k = 0; k < 4; ++k) px[4 * i + k] = bytes.readFloatLE(16 * i + 4 * k);
    } else {
      die(`cannot decode glInternalFormat 0x${h.glInternalFormat.toString(16)}`);
    }
  }
  writeFileSync(out, Buffer.from(px.buffer));
}

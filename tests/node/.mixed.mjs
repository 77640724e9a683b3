// node mixed.mjs ORIG.ktx2 DEC.ktx2: PSNR (peak = max |orig|) overall, of
// blocks whose texels mix signs, and of the rest; worst texel.
import { readFileSync } from 'node:fs';
import { read } from 'ktx-parse';
const load = (f) => { const c = read(new Uint8Array(readFileSync(f))); const l = c.levels[0].levelData;
  return { w: c.pixelWidth, h: c.pixelHeight, px: new Float32Array(l.buffer.slice(l.byteOffset, l.byteOffset + l.byteLength)) }; };
const a = load(process.argv[2]), b = load(process.argv[3]);
let peak = 0; for (let i = 0; i < a.px.length; i += 4) for (let k = 0; k < 3; k++) peak = Math.max(peak, Math.abs(a.px[i + k]));
const acc = { all: [0, 0], mixed: [0, 0], rest: [0, 0] }; let worst = [0];
for (let by = 0; by < a.h; by += 4) for (let bx = 0; bx < a.w; bx += 4) {
  let pos = false, neg = false, se = 0, n = 0;
  for (let y = by; y < by + 4; y++) for (let x = bx; x < bx + 4; x++) for (let k = 0; k < 3; k++) {
    const i = (y * a.w + x) * 4 + k, v = a.px[i]; if (v > 0) pos = true; if (v < 0) neg = true;
    const d = b.px[i] - v; se += d * d; n++;
    if (Math.abs(d) > worst[0]) worst = [Math.abs(d), v, b.px[i]];
  }
  const key = pos && neg ? 'mixed' : 'rest';
  acc[key][0] += se; acc[key][1] += n; acc.all[0] += se; acc.all[1] += n;
}
const psnr = ([se, n]) => n ? (10 * Math.log10(peak * peak / (se / n))).toFixed(2) : '-';
console.log(`peak ${peak} all ${psnr(acc.all)} mixed ${psnr(acc.mixed)} (${acc.mixed[1] / 48} blocks) rest ${psnr(acc.rest)} worst ${worst.map((v) => v.toFixed(3)).join(' ')}`);
{
  let wb = null, we = 0;
  for (let by = 0; by < a.h; by += 4) for (let bx = 0; bx < a.w; bx += 4) {
    let e = 0;
    for (let y = by; y < by + 4; y++) for (let x = bx; x < bx + 4; x++) for (let k = 0; k < 3; k++) {
      const i = (y * a.w + x) * 4 + k; e = Math.max(e, Math.abs(b.px[i] - a.px[i]) / Math.max(1, Math.abs(a.px[i]))); }
    if (e > we) { we = e; wb = [bx, by]; }
  }
  console.log('worst block', wb, we.toFixed(3));
  for (let y = wb[1]; y < wb[1] + 4; y++) for (let x = wb[0]; x < wb[0] + 4; x++) {
    const i = (y * a.w + x) * 4;
    console.log(Array.from(a.px.slice(i, i + 3)).map((v) => v.toFixed(3)).join(' '), ' -> ', Array.from(b.px.slice(i, i + 3)).map((v) => v.toFixed(3)).join(' '));
  }
}

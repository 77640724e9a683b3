// The direction test of GPU cube maps, independent of texkit's own tables:
//   node cube-directions.mjs latlong FILE.pfm W
//     writes a W x W/2 lat-long whose texels are their own direction
//     (d * 0.5 + 0.5) in the right-handed, y-up frame of OpenEXR and glTF:
//     the image centre looks down +Z, +X a quarter of the way across (to
//     the left of the centre, as a right-handed viewer inside sees it).
//   node cube-directions.mjs check FACE_FILE FACE N [threejs]
//     checks an N x N face of RGBA32F texels (a KTX2 cube's face, +X -X +Y
//     -Y +Z -Z = 0..5) against the direction the OpenGL specification's
//     cube-map table gives each texel centre (what texture(cube, d)
//     returns there); with threejs, against that direction with x negated,
//     which is what three.js's lookup (flipEnvMap) asks for; prints the
//     largest error.
//   node cube-directions.mjs dirs FILE M
//     writes M directions spread over the sphere (a fixed sequence), as
//     float32 x, y, z, for tests/gl/cube_sample.c.
//   node cube-directions.mjs pfm RAW W H OUT.pfm
//     the first three channels of RAW (float32 RGBA, rows from the top,
//     as tests/gl/gl_sample.cpp writes them) as a PFM, for idiff.
//   node cube-directions.mjs compare OUT DIRS [threejs|turned]
//     compares what the driver sampled at each direction (OUT, float32
//     RGBA) with the direction lat-long's value there (d * 0.5 + 0.5; x
//     negated for threejs, x and z, half a turn about +Y, for turned);
//     prints the largest error.
import { readFileSync, writeFileSync } from 'node:fs';

const [mode, file, a] = process.argv.slice(2);
if (mode === 'latlong') {
  const w = Number(a), h = w / 2;
  const header = Buffer.from(`PF\n${w} ${h}\n-1.0\n`, 'ascii');
  const data = new Float32Array(w * h * 3);
  for (let row = 0; row < h; ++row) { // PFM rows go bottom to top
    const v = 1 - (row + 0.5) / h;
    for (let x = 0; x < w; ++x) {
      const u = (x + 0.5) / w;
      const lon = (0.5 - u) * 2 * Math.PI, lat = (0.5 - v) * Math.PI;
      const d = [Math.sin(lon) * Math.cos(lat), Math.sin(lat), Math.cos(lon) * Math.cos(lat)];
      for (let k = 0; k < 3; ++k) data[(row * w + x) * 3 + k] = d[k] * 0.5 + 0.5;
    }
  }
  writeFileSync(file, Buffer.concat([header, Buffer.from(data.buffer)]));
} else if (mode === 'dirs') {
  const m = Number(a), out = new Float32Array(m * 3);
  for (let i = 0; i < m; ++i) { // a Fibonacci sphere, turned off the axes
    const y = 1 - (2 * (i + 0.5)) / m, r = Math.sqrt(1 - y * y), phi = i * 2.399963229728653 + 0.3;
    out.set([r * Math.cos(phi), y, r * Math.sin(phi)], i * 3);
  }
  writeFileSync(file, Buffer.from(out.buffer));
} else if (mode === 'pfm') {
  const w = Number(a), h = Number(process.argv[5]);
  const b = readFileSync(file), px = new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4);
  const out = new Float32Array(w * h * 3);
  for (let y = 0; y < h; ++y) // PFM rows go bottom to top
    for (let x = 0; x < w; ++x)
      for (let k = 0; k < 3; ++k) out[((h - 1 - y) * w + x) * 3 + k] = px[(y * w + x) * 4 + k];
  writeFileSync(process.argv[6], Buffer.concat([Buffer.from(`PF\n${w} ${h}\n-1.0\n`, 'ascii'),
                                                Buffer.from(out.buffer)]));
} else if (mode === 'compare') {
  const [sx, sz] = { threejs: [-1, 1], turned: [-1, -1] }[process.argv[5]] ?? [1, 1];
  const read = (f) => { const b = readFileSync(f); return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4); };
  const got = read(file), dirs = read(a);
  let worst = 0;
  for (let i = 0; i < dirs.length / 3; ++i) {
    const d = [sx * dirs[3 * i], dirs[3 * i + 1], sz * dirs[3 * i + 2]];
    for (let k = 0; k < 3; ++k) worst = Math.max(worst, Math.abs(got[4 * i + k] - (d[k] * 0.5 + 0.5)));
  }
  console.log(worst.toFixed(4));
} else {
  const face = Number(a), n = Number(process.argv[5]);
  const flip = process.argv[6] === 'threejs' ? -1 : 1;
  const buf = readFileSync(file);
  const px = new Float32Array(buf.buffer, buf.byteOffset, buf.byteLength / 4);
  let worst = 0;
  for (let y = 0; y < n; ++y)
    for (let x = 0; x < n; ++x) {
      const sc = (2 * (x + 0.5)) / n - 1, tc = (2 * (y + 0.5)) / n - 1;
      // OpenGL 4.6, table 8.19: major axis and (sc, tc) per face.
      const d = [[1, -tc, -sc], [-1, -tc, sc], [sc, 1, tc],
                 [sc, -1, -tc], [sc, -tc, 1], [-sc, -tc, -1]][face];
      d[0] *= flip;
      const l = Math.hypot(...d);
      for (let k = 0; k < 3; ++k)
        worst = Math.max(worst, Math.abs(px[(y * n + x) * 4 + k] * 2 - 1 - d[k] / l));
    }
  console.log(worst.toFixed(4));
}

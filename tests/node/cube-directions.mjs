// The direction test of GPU cube maps, independent of texkit's own tables:
//   node cube-directions.mjs latlong FILE.pfm W
//     writes a W x W/2 lat-long whose texels are their own direction
//     (d * 0.5 + 0.5) in the y-up frame where the image centre looks down
//     +Z and +X is to its right (glTF's and most HDRI sites').
//   node cube-directions.mjs check FACE_FILE FACE N
//     checks an N x N face of RGBA32F texels (a KTX2 cube's face, +X -X +Y
//     -Y +Z -Z = 0..5) against the direction the OpenGL specification's
//     cube-map table gives each texel centre; prints the largest error.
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
      const lon = (u - 0.5) * 2 * Math.PI, lat = (0.5 - v) * Math.PI;
      const d = [Math.sin(lon) * Math.cos(lat), Math.sin(lat), Math.cos(lon) * Math.cos(lat)];
      for (let k = 0; k < 3; ++k) data[(row * w + x) * 3 + k] = d[k] * 0.5 + 0.5;
    }
  }
  writeFileSync(file, Buffer.concat([header, Buffer.from(data.buffer)]));
} else {
  const face = Number(a), n = Number(process.argv[5]);
  const buf = readFileSync(file);
  const px = new Float32Array(buf.buffer, buf.byteOffset, buf.byteLength / 4);
  let worst = 0;
  for (let y = 0; y < n; ++y)
    for (let x = 0; x < n; ++x) {
      const sc = (2 * (x + 0.5)) / n - 1, tc = (2 * (y + 0.5)) / n - 1;
      // OpenGL 4.6, table 8.19: major axis and (sc, tc) per face.
      const d = [[1, -tc, -sc], [-1, -tc, sc], [sc, 1, tc],
                 [sc, -1, -tc], [sc, -tc, 1], [-sc, -tc, -1]][face];
      const l = Math.hypot(...d);
      for (let k = 0; k < 3; ++k)
        worst = Math.max(worst, Math.abs(px[(y * n + x) * 4 + k] * 2 - 1 - d[k] / l));
    }
  console.log(worst.toFixed(4));
}

// three.js's own path for a prefiltered environment atlas (texkit's
// diffuse-convolve --layout cubeuv), as far as it runs without WebGL:
//   node threejs-cubeuv.mjs load FILE.ktx2 DIR
//     loads FILE with three.js's KTX2Loader, checks it is what
//     MeshStandardMaterial.envMap takes with CubeUVReflectionMapping (a
//     2D half-float RGBA DataTexture in linear sRGB, the atlas's size),
//     and writes DIR/atlas.bin (the loader's texels, half floats, rows as
//     uploaded) and DIR/cubeuv.glsl: the CUBEUV_* defines WebGLProgram
//     makes from the image's height (its generateCubeUVSize, taken from
//     three's source) and three's cube_uv_reflection_fragment chunk, for
//     tests/gl/gl_sample.cpp to run on a real driver. Prints "W H".
//   node threejs-cubeuv.mjs queries W H R OUT.bin
//     the directions three.js shows the texels of a W x H texkit lat-long
//     at (OpenEXR's frame, centres on the edges; three.js's equirectUv
//     puts texkit's direction (x, y, z) at (z, y, -x)), with roughness R,
//     as float32 x y z r.
//   node threejs-cubeuv.mjs centres FILE.ktx2 M QUERIES.bin NORMALS.pfm
//     queries at the atlas's own texels of three.js's mip M, at the
//     roughness FILE says that tile holds (printed), and the directions
//     of texkit's frame they show as normals for diffuse-convolve --shade.
//   node threejs-cubeuv.mjs compare GOT.bin REF.ktx2
//     what the driver returned (float32 RGBA per query) against texkit's
//     GGX lat-long (REF, rgba32f): prints the relative RMS error over the
//     sphere (lat-long texels weighted by solid angle; a one-row REF
//     unweighted), the relative error of the
//     sphere's mean, and the 99th percentile and largest relative error of
//     a texel's summed channels.
import { readFileSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { read } from 'ktx-parse';
import { HalfFloatType, RGBAFormat, LinearSRGBColorSpace, CubeUVReflectionMapping } from 'three';
import { KTX2Loader } from 'three/examples/jsm/loaders/KTX2Loader.js';
import chunk from 'three/src/renderers/shaders/ShaderChunk/cube_uv_reflection_fragment.glsl.js';

const [mode, ...args] = process.argv.slice(2);
const die = (what) => { console.error(`threejs-cubeuv: ${what}`); process.exit(1); };

if (mode === 'load') {
  const [file, dir] = args;
  const bytes = readFileSync(file);
  // What KTX2Loader.load does with the bytes it fetched (node's fetch
  // takes no file: URLs; a raw format needs no transcoder, so no
  // detectSupport either).
  const texture = await new KTX2Loader()
    ._createTexture(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength))
    .catch((e) => die(`KTX2Loader: ${e.message ?? e}`));
  if (!texture.isDataTexture) die('not a DataTexture');
  if (texture.type !== HalfFloatType || texture.format !== RGBAFormat)
    die(`type ${texture.type} format ${texture.format}, not half-float RGBA`);
  if (texture.colorSpace !== LinearSRGBColorSpace) die(`colour space ${texture.colorSpace}`);
  texture.mapping = CubeUVReflectionMapping;
  const { width, height, data } = texture.image;
  // WebGLProgram's own function, from three's source (not exported).
  const require = createRequire(import.meta.url);
  const src = readFileSync(require.resolve('three').replace(/build\/three\.cjs$/, '') +
                           'src/renderers/webgl/WebGLProgram.js', 'utf8');
  const body = src.match(/function generateCubeUVSize\( parameters \) \{[\s\S]*?\n\}/);
  if (!body) die("three's WebGLProgram.js has no generateCubeUVSize");
  const generateCubeUVSize = new Function(`${body[0]}; return generateCubeUVSize;`)();
  const size = generateCubeUVSize({ envMapCubeUVHeight: height });
  if (Math.round(1 / size.texelWidth) !== width)
    die(`${width}x${height}: three.js reads an atlas ${Math.round(1 / size.texelWidth)} wide`);
  writeFileSync(`${dir}/atlas.bin`, Buffer.from(data.buffer, data.byteOffset, data.byteLength));
  writeFileSync(`${dir}/cubeuv.glsl`, [
    '#define ENVMAP_TYPE_CUBE_UV',
    `#define CUBEUV_TEXEL_WIDTH ${size.texelWidth}`,
    `#define CUBEUV_TEXEL_HEIGHT ${size.texelHeight}`,
    `#define CUBEUV_MAX_MIP ${size.maxMip}.0`, chunk].join('\n'));
  console.log(`${width} ${height}`);
} else if (mode === 'queries') {
  const [w, h, r, out] = [Number(args[0]), Number(args[1]), Number(args[2]), args[3]];
  const q = new Float32Array(w * h * 4);
  for (let y = 0; y < h; ++y)
    for (let x = 0; x < w; ++x) {
      const lon = Math.PI * (1 - 2 * x / (w - 1)), lat = Math.PI * (0.5 - y / (h - 1));
      const d = [Math.sin(lon) * Math.cos(lat), Math.sin(lat), Math.cos(lon) * Math.cos(lat)];
      q.set([d[2], d[1], -d[0], r], (y * w + x) * 4);
    }
  writeFileSync(out, Buffer.from(q.buffer));
} else if (mode === 'centres') {
  // The atlas's own texels: the interior texel centres of the tile for
  // three.js's mip M (all six faces; the border texels lie past the face
  // edge, where three.js looks into the next face), each at the roughness
  // texkit says the tile holds (its texkit:roughness, top tile first),
  // where three.js must read that texel alone. Writes the queries and the
  // directions as a PFM of normals for diffuse-convolve --shade.
  const [file, mArg, outQ, outN] = args;
  const c = read(new Uint8Array(readFileSync(file)));
  const lodMax = Math.log2(c.pixelHeight) - 2, m = Number(mArg);
  const claimed = new TextDecoder().decode(c.keyValue['texkit:roughness']).replace(/\0$/, '')
    .split(' ').map(Number);
  const r = claimed[m >= 4 ? lodMax - m : lodMax - 4 + (4 - m)];
  const S = m >= 4 ? 2 ** m : 16, q = [], n = [];
  for (let face = 0; face < 6; ++face)
    for (let j = 1; j < S - 1; ++j)
      for (let i = 1; i < S - 1; ++i) {
        // getUV's inverse: texel (i, j) is read at uv = (i + 0.5 - 1) / (S - 2).
        const a = 2 * (i - 0.5) / (S - 2) - 1, b = 2 * (j - 0.5) / (S - 2) - 1;
        const d = [[1, b, a], [-a, 1, -b], [-a, b, 1], [-1, b, -a], [-a, -1, b], [a, b, -1]][face];
        const l = Math.hypot(...d);
        // three.js's (x, y, z) shows texkit's (-z, y, x).
        q.push(d[0] / l, d[1] / l, d[2] / l, r), n.push(-d[2] / l, d[1] / l, d[0] / l);
      }
  writeFileSync(outQ, Buffer.from(new Float32Array(q).buffer));
  writeFileSync(outN, Buffer.concat([Buffer.from(`PF\n${n.length / 3} 1\n-1.0\n`, 'ascii'),
                                     Buffer.from(new Float32Array(n).buffer)]));
  console.log(r);
} else if (mode === 'compare') {
  const b = readFileSync(args[0]), got = new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4);
  const c = read(new Uint8Array(readFileSync(args[1])));
  if (c.vkFormat !== 109) die(`${args[1]}: vkFormat ${c.vkFormat}, not rgba32f`);
  const [w, h] = [c.pixelWidth, c.pixelHeight], l0 = c.levels[0].levelData;
  const ref = new Float32Array(l0.buffer.slice(l0.byteOffset, l0.byteOffset + l0.byteLength));
  if (got.length !== w * h * 4) die(`${got.length / 4} samples for ${w}x${h} texels`);
  // Each texel's weight: its solid angle (cos latitude; the poles' rows
  // a quarter row), for the sphere's mean.
  let se = 0, ss = 0, worst = 0, gm = 0, rm = 0;
  const rel = [];
  for (let i = 0; i < w * h; ++i) {
    const y = Math.floor(i / w), lat = Math.PI * (0.5 - y / (h - 1));
    const wt = h > 1 ? Math.max(Math.cos(lat), Math.PI / (4 * (h - 1))) : 1;
    let dsum = 0, rsum = 0;
    for (let k = 0; k < 3; ++k) {
      const want = ref[4 * i + k], g = got[4 * i + k];
      se += wt * (g - want) ** 2, ss += wt * want ** 2, dsum += g - want, rsum += want;
      gm += wt * g, rm += wt * want;
    }
    rel.push(Math.abs(dsum) / rsum);
    worst = Math.max(worst, Math.abs(dsum) / rsum);
  }
  rel.sort((a, b) => a - b);
  const p99 = rel[Math.floor(0.99 * (rel.length - 1))];
  console.log([Math.sqrt(se / ss), gm / rm - 1, p99, worst].map((v) => v.toFixed(5)).join(' '));
} else {
  die('modes: load FILE DIR | queries W H R OUT | centres FILE M Q N | compare GOT REF.ktx2');
}

// A textured box in the shape of the glTF Sample Assets' BoxTextured (24
// vertices with normals, tangents and UVs, 36 indices), two materials over
// its two halves, for gltf2ktx2's tests:
//   node gltf-box.mjs OUT.gltf|OUT.glb BASE NORMAL ORM EMISSIVE [OCCLUSION] [options]
// Material 0 samples BASE as base colour, NORMAL as its normal map, ORM as
// occlusion and as metallic-roughness (one image, two data uses; OCCLUSION
// instead for occlusion when given) and EMISSIVE as emissive; material 1 samples BASE again (a second texture of
// the same image, clamped). Options:
//   --embed      images inside the buffer (a .glb is always so), else files
//                named relative to OUT
//   --data-uris  buffer and images as base64 data URIs (.gltf only)
//   --conflict   material 1 samples BASE as occlusion (data): refused
import { readFileSync, writeFileSync } from 'node:fs';
import { basename, dirname, relative, resolve } from 'node:path';

const [out, ...rest] = process.argv.slice(2);
const files = rest.filter((a) => !a.startsWith('--'));
const flags = new Set(rest.filter((a) => a.startsWith('--')));
const glb = out.endsWith('.glb');
const embed = glb || flags.has('--embed');
const dataUris = flags.has('--data-uris');

// The cube's faces: normal, tangent, and the two axes spanning the face.
const faces = [
  [[1, 0, 0], [0, 0, -1], [0, 1, 0]], [[-1, 0, 0], [0, 0, 1], [0, 1, 0]],
  [[0, 1, 0], [1, 0, 0], [0, 0, -1]], [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
  [[0, 0, 1], [1, 0, 0], [0, 1, 0]], [[0, 0, -1], [-1, 0, 0], [0, 1, 0]],
];
const pos = [], nrm = [], tan = [], uv = [], idx = [];
for (const [n, u, v] of faces) {
  const base = pos.length / 3;
  for (const [a, b] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
    for (let k = 0; k < 3; ++k) pos.push(0.5 * (n[k] + a * u[k] + b * v[k]));
    nrm.push(...n);
    tan.push(...u, 1);
    uv.push((a + 1) / 2, (1 - b) / 2);
  }
  idx.push(base, base + 1, base + 2, base, base + 2, base + 3);
}
const chunks = [];
let length = 0;
const views = [];
const add = (bytes, target) => {
  while (length % 4) { chunks.push(new Uint8Array(1)); length += 1; }
  const view = { buffer: 0, byteOffset: length, byteLength: bytes.byteLength };
  if (target) view.target = target;
  views.push(view);
  chunks.push(new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength));
  length += bytes.byteLength;
  return views.length - 1;
};
const accessors = [
  { bufferView: add(new Float32Array(pos), 34962), componentType: 5126, count: 24, type: 'VEC3',
    min: [-0.5, -0.5, -0.5], max: [0.5, 0.5, 0.5] },
  { bufferView: add(new Float32Array(nrm), 34962), componentType: 5126, count: 24, type: 'VEC3' },
  { bufferView: add(new Float32Array(tan), 34962), componentType: 5126, count: 24, type: 'VEC4' },
  { bufferView: add(new Float32Array(uv), 34962), componentType: 5126, count: 24, type: 'VEC2' },
  { bufferView: add(new Uint16Array(idx.slice(0, 18)), 34963), componentType: 5123, count: 18, type: 'SCALAR' },
  { bufferView: add(new Uint16Array(idx.slice(18)), 34963), componentType: 5123, count: 18, type: 'SCALAR' },
];
const mime = (f) => (/\.jpe?g$/i.test(f) ? 'image/jpeg' : 'image/png');
const images = files.map((f, i) => {
  const name = ['base', 'normal', 'orm', 'emissive', 'occlusion'][i];
  if (dataUris) return { name, uri: `data:${mime(f)};base64,${readFileSync(f).toString('base64')}` };
  if (embed) return { name, mimeType: mime(f), bufferView: add(new Uint8Array(readFileSync(f))) };
  return { name, uri: encodeURI(relative(dirname(resolve(out)), resolve(f))) };
});
const bin = new Uint8Array(Math.ceil(length / 4) * 4);
let at = 0;
for (const c of chunks) { bin.set(c, at); at += c.byteLength; }
const attributes = { POSITION: 0, NORMAL: 1, TANGENT: 2, TEXCOORD_0: 3 };
const gltf = {
  asset: { version: '2.0', generator: 'texkit tests/node/gltf-box.mjs' },
  scene: 0,
  scenes: [{ nodes: [0] }],
  nodes: [{ mesh: 0 }],
  meshes: [{ primitives: [{ attributes, indices: 4, material: 0 }, { attributes, indices: 5, material: 1 }] }],
  materials: [
    { name: 'front',
      pbrMetallicRoughness: { baseColorTexture: { index: 0 }, metallicRoughnessTexture: { index: 2 } },
      normalTexture: { index: 1 }, occlusionTexture: { index: files.length > 4 ? 5 : 2 },
      emissiveTexture: { index: 3 }, emissiveFactor: [1, 1, 1] },
    flags.has('--conflict')
      ? { name: 'back', occlusionTexture: { index: 4 } }
      : { name: 'back', pbrMetallicRoughness: { baseColorTexture: { index: 4 } } },
  ],
  samplers: [{ magFilter: 9729, minFilter: 9987 }, { magFilter: 9729, minFilter: 9987, wrapS: 33071, wrapT: 33071 }],
  textures: [
    { sampler: 0, source: 0 }, { sampler: 0, source: 1 }, { sampler: 0, source: 2 },
    { sampler: 0, source: 3 }, { sampler: 1, source: 0 },
    ...(files.length > 4 ? [{ sampler: 0, source: 4 }] : []),
  ],
  images,
  accessors,
  bufferViews: views,
  buffers: [{ byteLength: bin.byteLength }],
};
if (glb) {
  const json = new TextEncoder().encode(JSON.stringify(gltf));
  const jsonLength = Math.ceil(json.byteLength / 4) * 4;
  const total = 12 + 8 + jsonLength + 8 + bin.byteLength;
  const file = new Uint8Array(total);
  const dv = new DataView(file.buffer);
  dv.setUint32(0, 0x46546c67, true); dv.setUint32(4, 2, true); dv.setUint32(8, total, true);
  dv.setUint32(12, jsonLength, true); dv.setUint32(16, 0x4e4f534a, true);
  file.fill(0x20, 20, 20 + jsonLength);
  file.set(json, 20);
  dv.setUint32(20 + jsonLength, bin.byteLength, true); dv.setUint32(24 + jsonLength, 0x004e4942, true);
  file.set(bin, 28 + jsonLength);
  writeFileSync(out, file);
} else {
  const binName = basename(out).replace(/\.gltf$/, '') + '.bin';
  if (dataUris) {
    gltf.buffers[0].uri = `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}`;
  } else {
    gltf.buffers[0].uri = binName;
    writeFileSync(resolve(dirname(out), binName), bin);
  }
  writeFileSync(out, JSON.stringify(gltf, null, 2));
}

// Babylon.js's own reading of a glTF EXT_lights_image_based light (a
// texkit bundle's ibl.gltf), for the driver to sample as Babylon.js does:
//   node babylon-cube.mjs GLTF DIRS OUTDIR [right-handed]
// loads GLTF with Babylon.js's glTF loader into a scene (left-handed, its
// default, or right-handed) on its NullEngine, with a node at the origin
// and a mirror PBR material on a sphere under it, then writes into OUTDIR
//   f0.bin .. f5.bin  level 0 as Babylon.js uploads it: the images its
//                     loader hands the engine for GL face 0..5 (+X -X +Y -Y
//                     +Z -Z), flipped as the texture's invertY asks
//                     (UNPACK_FLIP_Y_WEBGL), RGBD decoded as its shaders'
//                     fromRGBD does; float32 RGBA, GL rows (t = 0 first)
//   look.bin          for each glTF direction d in DIRS (float32 x, y, z),
//                     the vector Babylon.js's PBR shader hands textureCube
//                     where a mirror reflects d to the eye: the node's world
//                     matrix (the loader's root conversion), the reflect and
//                     reflectionMatrix of computeCubicCoords, and the
//                     defines Babylon.js computed for the material
//                     (INVERTCUBICMAP, REFLECTIONMAP_OPPOSITEZ)
// and prints the defines. The null engine takes the upload path of a GPU
// without LOD sampling (each image straight into its face, invertY);
// browsers with half-float render targets decode each image in a post
// process into the face instead (the image uploaded with invertY, drawn
// with vUV = position / 2 + 1/2: row t of the image's texture lands on row
// t of the face, the same orientation; read in environmentTextureTools,
// not run here).
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { inflateSync } from 'node:zlib';
import { NullEngine } from '@babylonjs/core/Engines/nullEngine.js';
import { Scene } from '@babylonjs/core/scene.js';
import { AppendSceneAsync } from '@babylonjs/core/Loading/sceneLoader.js';
import { Vector3 } from '@babylonjs/core/Maths/math.vector.js';
import { MeshBuilder } from '@babylonjs/core/Meshes/meshBuilder.js';
import { PBRMaterial } from '@babylonjs/core/Materials/PBR/pbrMaterial.js';
import { reflectionFunction } from '@babylonjs/core/Shaders/ShadersInclude/reflectionFunction.js';
import { pbrBlockReflection } from '@babylonjs/core/Shaders/ShadersInclude/pbrBlockReflection.js';
import '@babylonjs/loaders/glTF/2.0/index.js';

const [gltfFile, dirsFile, outDir, hand] = process.argv.slice(2);

// An 8-bit RGBA PNG, non-interlaced (what texkit writes), as rows from the
// top: enough to stand in for the browser's image decoder.
function decodePng(bytes) {
  const buf = Buffer.from(bytes);
  let pos = 8, width = 0, height = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString('latin1', pos + 4, pos + 8);
    const body = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      if (body[8] !== 8 || body[9] !== 6 || body[12] !== 0) throw new Error('not 8-bit RGBA');
    } else if (type === 'IDAT') idat.push(body);
    pos += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat)), stride = width * 4;
  const out = new Uint8Array(height * stride);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1);
    for (let i = 0; i < stride; ++i) {
      const a = i >= 4 ? out[y * stride + i - 4] : 0, b = y ? out[(y - 1) * stride + i] : 0;
      const c = i >= 4 && y ? out[(y - 1) * stride + i - 4] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const pred = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][filter];
      out[y * stride + i] = (src[i] + pred) & 255;
    }
  }
  return { width, height, data: out };
}

// The glTF with its images inlined (the loader then needs no file system)
// and a node to hang the mirror on.
const gltf = JSON.parse(readFileSync(gltfFile, 'utf8'));
for (const image of gltf.images) {
  const png = readFileSync(join(dirname(gltfFile), image.uri));
  image.uri = 'data:image/png;base64,' + png.toString('base64');
}
gltf.nodes = [{ name: 'probe' }];
gltf.scenes[gltf.scene ?? 0].nodes = [0];

const engine = new NullEngine();
// The few WebGL calls RawCubeTexture's constructor makes outside the null
// engine: constants are distinct numbers, calls do nothing.
const constants = new Map();
engine._gl = new Proxy({}, {
  get: (_, name) => typeof name !== 'string' ? undefined
    : /^[A-Z][A-Z0-9_]*$/.test(name) ? constants.get(name) ?? constants.set(name, 0x10000 + constants.size).get(name)
    : () => null,
});
engine._features.forceBitmapOverHTMLImageElement = true;
engine.createImageBitmap = async (blob) => decodePng(await blob.arrayBuffer());
const uploads = [];
engine._uploadImageToTexture = (texture, image, face, lod) =>
  uploads.push({ texture, image, face, lod, invertY: texture.invertY });
const scene = new Scene(engine);
scene.useRightHandedSystem = hand === 'right-handed';
await AppendSceneAsync('data:' + JSON.stringify(gltf), scene, { pluginExtension: '.gltf' });

const env = scene.environmentTexture;
if (!env || !env.isCube) throw new Error('the loader set no cube environment');
const probe = scene.getTransformNodeByName('probe');
const sphere = MeshBuilder.CreateSphere('mirror', { diameter: 1 }, scene);
sphere.parent = probe;
const material = new PBRMaterial('mirror', scene);
material.metallic = 1;
material.roughness = 0;
sphere.material = material;
material.isReadyForSubMesh(sphere, sphere.subMeshes[0]);
const defines = sphere.subMeshes[0].materialDefines;
if (!defines || !defines.REFLECTION || !defines.REFLECTIONMAP_CUBIC)
  throw new Error('the material does not sample the light as a cubic reflection');

// Level 0, face by face, as the engine received it.
mkdirSync(outDir, { recursive: true });
const level0 = uploads.filter((u) => u.texture === env._texture && u.lod === 0);
if (level0.length !== 6) throw new Error(`level 0 arrived as ${level0.length} uploads`);
for (const { image, face, invertY } of level0) {
  const { width: w, height: h, data } = image;
  const texels = new Float32Array(w * h * 4);
  for (let t = 0; t < h; ++t) {
    const row = invertY ? h - 1 - t : t;
    for (let s = 0; s < w; ++s) {
      const i = (row * w + s) * 4, o = (t * w + s) * 4, d = data[i + 3] / 255;
      for (let k = 0; k < 3; ++k) texels[o + k] = Math.pow(data[i + k] / 255, 2.2) / d;
      texels[o + 3] = 1;
    }
  }
  writeFileSync(join(outDir, `f${face}.bin`), Buffer.from(texels.buffer));
}

// The lookup: computeCubicCoords(worldPos, worldNormal, eye, reflectionMatrix),
// then createReflectionCoords's OPPOSITEZ, as these shader lines say (a
// Babylon.js that says otherwise stops the test).
for (const [chunk, line] of [
  [reflectionFunction, 'vec3 computeCubicCoords(vec4 worldPos,vec3 worldNormal,vec3 eyePosition,mat4 reflectionMatrix)\n' +
    '{vec3 viewDir=normalize(worldPos.xyz-eyePosition);vec3 coords=reflect(viewDir,worldNormal);' +
    'coords=vec3(reflectionMatrix*vec4(coords,0));\n#ifdef INVERTCUBICMAP\ncoords.y*=-1.0;\n#endif\nreturn coords;}'],
  [pbrBlockReflection, 'vec3 reflectionVector=computeReflectionCoords(vec4(vPositionW,1.0),normalW);\n#endif\n' +
    '#ifdef REFLECTIONMAP_OPPOSITEZ\nreflectionVector.z*=-1.0;\n#endif\n#ifdef REFLECTIONMAP_3D\nreflectionCoords=reflectionVector;'],
]) {
  if (!chunk.shader.includes(line)) throw new Error(`${chunk.name} no longer reads:\n${line}`);
}
const world = probe.computeWorldMatrix(true);
const reflection = env.getReflectionTextureMatrix();
const dirs = new Float32Array(readFileSync(dirsFile).buffer.slice(0));
const look = new Float32Array(dirs.length);
for (let i = 0; i < dirs.length; i += 3) {
  const d = new Vector3(dirs[i], dirs[i + 1], dirs[i + 2]);
  // A mirror whose normal is d, seen from the eye along d: reflects d.
  const normalW = Vector3.TransformNormal(d, world).normalize();
  const viewDir = Vector3.TransformNormal(d.scale(-1), world).normalize();
  const r = viewDir.subtract(normalW.scale(2 * Vector3.Dot(viewDir, normalW)));
  const c = Vector3.TransformNormal(r, reflection);
  if (defines.INVERTCUBICMAP) c.y *= -1;
  if (defines.REFLECTIONMAP_OPPOSITEZ) c.z *= -1;
  look.set([c.x, c.y, c.z], i);
}
writeFileSync(join(outDir, 'look.bin'), Buffer.from(look.buffer));
console.log(`INVERTCUBICMAP=${defines.INVERTCUBICMAP} REFLECTIONMAP_OPPOSITEZ=${defines.REFLECTIONMAP_OPPOSITEZ}`,
  `invertY=${level0[0].invertY} textureLOD=${engine.getCaps().textureLOD}`);

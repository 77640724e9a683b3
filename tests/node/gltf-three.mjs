// A GLB through three.js's GLTFLoader (npm three), as a web page loads it,
// with its KTX2 textures transcoded by Basis Universal's transcoder (the one
// three.js ships for KTX2Loader) to RGBA32:
//   node gltf-three.mjs IN.glb OUTDIR
// KTX2Loader itself runs the transcoder in Web Workers and asks a WebGL
// renderer what it may transcode to; node has neither, so the loader given
// to GLTFLoader here does the same work in-process: it reads the KTX2 the
// GLTFLoader hands it (a blob: URL of the image's bufferView), transcodes
// every level, and returns a CompressedTexture with the colour space its
// DFD says, as KTX2Loader does. Prints one line per material map,
//   MATERIAL MAP WxH levels N SPACE png
//   MATERIAL MAP WxH levels N SPACE ktx2 vkformat V model M channel C
//     transfer T primaries P zstd 0|1   (the KTX2's header and DFD)
// and writes level 0 of each KTX2 texture as OUTDIR/MATERIAL-MAP.ppm (RGB)
// and OUTDIR/MATERIAL-MAP-alpha.pgm for texkit's tests to compare.
import { readFileSync, writeFileSync } from 'node:fs';
import { resolveObjectURL } from 'node:buffer';
import { loadBasisTranscoder } from './basis-transcoder.mjs';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { read } from 'ktx-parse';

globalThis.self = globalThis; // GLTFLoader takes URL from `self`, as in a worker or page
const [inFile, outDir] = process.argv.slice(2);
const die = (what) => { console.error(`gltf-three: ${inFile}: ${what}`); process.exit(1); };

const basis = await loadBasisTranscoder();

const ktx2Loader = {
  load(url, onLoad, onProgress, onError) {
    resolveObjectURL(url).arrayBuffer().then((buffer) => {
      const bytes = new Uint8Array(buffer);
      const container = read(bytes);
      const file = new basis.KTX2File(bytes);
      if (!file.isValid() || !file.isUASTC() || !file.startTranscoding())
        throw new Error('the transcoder does not take it');
      const mipmaps = [];
      for (let l = 0; l < file.getLevels(); ++l) {
        const info = file.getImageLevelInfo(l, 0, 0);
        const out = new Uint8Array(file.getImageTranscodedSizeInBytes(l, 0, 0, 13));
        if (!file.transcodeImage(out, l, 0, 0, 13, 0, -1, -1)) throw new Error(`level ${l} does not transcode`);
        mipmaps.push({ data: out, width: info.origWidth, height: info.origHeight });
      }
      file.close();
      file.delete();
      const texture = new THREE.CompressedTexture(mipmaps, mipmaps[0].width, mipmaps[0].height,
        THREE.RGBAFormat, THREE.UnsignedByteType);
      texture.minFilter = mipmaps.length === 1 ? THREE.LinearFilter : THREE.LinearMipmapLinearFilter;
      texture.colorSpace = container.dataFormatDescriptor[0].transferFunction === 2
        ? THREE.SRGBColorSpace : THREE.NoColorSpace;
      texture.needsUpdate = true;
      const dfd = container.dataFormatDescriptor[0];
      texture.userData.ktx2 = `vkformat ${container.vkFormat} model ${dfd.colorModel} `
        + `channel ${dfd.samples[0].channelType & 0xF} transfer ${dfd.transferFunction} `
        + `primaries ${dfd.colorPrimaries} zstd ${container.supercompressionScheme === 2 ? 1 : 0}`;
      onLoad(texture);
    }).catch(onError);
  },
};

const loader = new GLTFLoader();
loader.setKTX2Loader(ktx2Loader);
const data = readFileSync(inFile);
const gltf = await new Promise((resolve, reject) =>
  loader.parse(data.buffer.slice(data.byteOffset, data.byteOffset + data.byteLength), '', resolve, reject))
  .catch((e) => die(`GLTFLoader: ${e.message ?? e}`));

const maps = ['map', 'normalMap', 'aoMap', 'roughnessMap', 'metalnessMap', 'emissiveMap'];
const seen = new Set();
gltf.scene.traverse((object) => {
  if (!object.isMesh) return;
  const material = object.material;
  if (seen.has(material.uuid)) return;
  seen.add(material.uuid);
  for (const name of maps) {
    const texture = material[name];
    if (!texture) continue;
    // GLTFLoader clones a texture per use: its mipmaps are the loaded one's.
    const top = texture.mipmaps?.[0] ?? texture.image;
    const ktx2 = texture.userData.mimeType === 'image/ktx2';
    console.log(`${material.name} ${name} ${top.width}x${top.height} levels ${texture.mipmaps?.length ?? 1} `
      + `${texture.colorSpace || 'none'} ${ktx2 ? `ktx2 ${texture.userData.ktx2}` : 'png'}`);
    if (!ktx2) continue;
    const { width, height, data: rgba } = top;
    const rgb = Buffer.alloc(width * height * 3), alpha = Buffer.alloc(width * height);
    for (let i = 0; i < width * height; ++i) {
      rgb[3 * i] = rgba[4 * i]; rgb[3 * i + 1] = rgba[4 * i + 1]; rgb[3 * i + 2] = rgba[4 * i + 2];
      alpha[i] = rgba[4 * i + 3];
    }
    const base = `${outDir}/${material.name}-${name}`;
    writeFileSync(`${base}.ppm`, Buffer.concat([Buffer.from(`P6\n${width} ${height}\n255\n`), rgb]));
    writeFileSync(`${base}-alpha.pgm`, Buffer.concat([Buffer.from(`P5\n${width} ${height}\n255\n`), alpha]));
  }
});
if (seen.size === 0) die('no mesh with a material');

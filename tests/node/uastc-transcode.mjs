// A UASTC KTX2 through Basis Universal's own transcoder, the one three.js
// ships for its KTX2Loader (npm three, examples/jsm/libs/basis):
//   node uastc-transcode.mjs IN.ktx2 OUT_PREFIX
// Checks what KHR_texture_basisu asks of the file (VK_FORMAT_UNDEFINED, the
// UASTC colour model, 4x4 blocks of 16 bytes, the levels), transcodes every
// level to RGBA32, BC7 and ASTC 4x4 and writes each as a plain KTX2
// (OUT_PREFIX-rgba32.ktx2, -bc7.ktx2, -astc.ktx2: rgba8, bc7 and astc-4x4,
// sRGB when IN is) for texkit and OpenImageIO to read. Prints
// "levels N WxH alpha|opaque"; exits 1 with the reason otherwise.
import { readFileSync, writeFileSync } from 'node:fs';
import { loadBasisTranscoder } from './basis-transcoder.mjs';
import { read, write, createDefaultContainer } from 'ktx-parse';

const [inFile, prefix] = process.argv.slice(2);
const die = (what) => { console.error(`uastc-transcode: ${inFile}: ${what}`); process.exit(1); };
const bytes = new Uint8Array(readFileSync(inFile));
const ktx = read(bytes);
const dfd = ktx.dataFormatDescriptor[0];
if (ktx.vkFormat !== 0) die(`vkFormat ${ktx.vkFormat}, not VK_FORMAT_UNDEFINED`);
if (dfd.colorModel !== 166) die(`colour model ${dfd.colorModel}, not KHR_DF_MODEL_UASTC (166)`);
if (dfd.texelBlockDimension.join() !== '3,3,0,0') die(`blocks ${dfd.texelBlockDimension}, not 4x4`);
if (dfd.samples.length !== 1 || dfd.samples[0].bitLength !== 127) die('not one 128-bit sample');
const channel = dfd.samples[0].channelType & 0xF;
if (channel !== 0 && channel !== 3) die(`channel ${channel}, not RGB (0) or RGBA (3)`);
const srgb = dfd.transferFunction === 2;

const basis = await loadBasisTranscoder();
const file = new basis.KTX2File(bytes);
if (!file.isValid()) die('the transcoder does not take it');
if (!file.isUASTC()) die('the transcoder does not see UASTC');
if (file.getHasAlpha() !== (channel === 3)) die('the transcoder sees other alpha');
if (!file.startTranscoding()) die('startTranscoding failed');

const targets = [
  // name, transcoder format (cTFRGBA32, cTFBC7_RGBA, cTFASTC_4x4_RGBA), VkFormat (linear, sRGB)
  ['rgba32', 13, 37, 43],
  ['bc7', 6, 145, 146],
  ['astc', 10, 157, 158],
];
const levels = ktx.levels.length;
for (const [name, format, vkLinear, vkSrgb] of targets) {
  const out = createDefaultContainer();
  out.vkFormat = srgb ? vkSrgb : vkLinear;
  out.typeSize = 1;
  out.pixelWidth = ktx.pixelWidth;
  out.pixelHeight = ktx.pixelHeight;
  out.pixelDepth = 0;
  out.layerCount = 0;
  out.faceCount = 1;
  out.supercompressionScheme = 0;
  out.keyValue = { KTXorientation: 'rd' };
  out.dataFormatDescriptor[0].transferFunction = srgb ? 2 : 1;
  out.dataFormatDescriptor[0].colorModel = name === 'rgba32' ? 1 : name === 'bc7' ? 134 : 162;
  out.dataFormatDescriptor[0].texelBlockDimension = name === 'rgba32' ? [0, 0, 0, 0] : [3, 3, 0, 0];
  out.dataFormatDescriptor[0].bytesPlane = [name === 'rgba32' ? 4 : 16, 0, 0, 0, 0, 0, 0, 0];
  out.dataFormatDescriptor[0].samples = name === 'rgba32'
    ? [0, 1, 2, 15].map((c, i) => ({ bitOffset: 8 * i, bitLength: 7, channelType: c | (srgb && c === 15 ? 0x40 : 0),
      samplePosition: [0, 0, 0, 0], sampleLower: 0, sampleUpper: 255 }))
    : [{ bitOffset: 0, bitLength: 127, channelType: 0, samplePosition: [0, 0, 0, 0], sampleLower: 0, sampleUpper: 0xFFFFFFFF }];
  for (let l = 0; l < levels; l++) {
    const size = file.getImageTranscodedSizeInBytes(l, 0, 0, format);
    const dst = new Uint8Array(size);
    if (!file.transcodeImage(dst, l, 0, 0, format, 0, -1, -1)) die(`level ${l} does not transcode to ${name}`);
    out.levels.push({ levelData: dst, uncompressedByteLength: size });
  }
  writeFileSync(`${prefix}-${name}.ktx2`, write(out));
}
file.close();
file.delete();
console.log(`levels ${levels} ${ktx.pixelWidth}x${ktx.pixelHeight} ${channel === 3 ? 'alpha' : 'opaque'}`);

// Babylon.js's own reading of glTF EXT_lights_image_based irradiance
// coefficients (texkit's --sh-format gltf, or the light of a bundle's
// ibl.gltf): as its glTF loader does (SphericalHarmonics.FromArray, times
// the light's intensity, convertIrradianceToLambertianRadiance,
// SphericalPolynomial.FromHarmonics), then the pre-scaled harmonics summed
// as its PBR shader's computeEnvironmentIrradiance does (SPHERICAL_HARMONICS),
// for every texel of a W x H lat-long in texkit's openexr frame (texel
// centres on the edges), looked up with the normal in the scene Babylon.js's
// glTF loader makes (left-handed: (x, y, z) there = (-x, y, z)_texkit).
//   node babylon-irradiance.mjs FILE W H   ->  "x y r g b" lines (E / pi)
import { readFileSync } from 'node:fs';
import { SphericalHarmonics, SphericalPolynomial } from '@babylonjs/core/Maths/sphericalPolynomial.js';

const [file, w, h] = process.argv.slice(2);
const json = JSON.parse(readFileSync(file, 'utf8'));
const light = Array.isArray(json)
  ? { irradianceCoefficients: json, intensity: 1 }
  : json.extensions.EXT_lights_image_based.lights[0];
const sh = SphericalHarmonics.FromArray(light.irradianceCoefficients);
sh.scaleInPlace(light.intensity ?? 1);
sh.convertIrradianceToLambertianRadiance();
const p = SphericalPolynomial.FromHarmonics(sh).preScaledHarmonics;
const W = Number(w), H = Number(h), lines = [];
for (let y = 0; y < H; y++) {
  for (let x = 0; x < W; x++) {
    const lon = Math.PI * (1 - 2 * x / (W - 1)), lat = Math.PI * (0.5 - y / (H - 1));
    const n = { x: -Math.sin(lon) * Math.cos(lat), y: Math.sin(lat), z: Math.cos(lon) * Math.cos(lat) };
    const terms = [
      [p.l00, 1], [p.l1_1, n.y], [p.l10, n.z], [p.l11, n.x], [p.l2_2, n.y * n.x],
      [p.l2_1, n.y * n.z], [p.l20, 3 * n.z * n.z - 1], [p.l21, n.z * n.x],
      [p.l22, n.x * n.x - n.y * n.y],
    ];
    const e = [0, 0, 0];
    for (const [c, t] of terms) {
      e[0] += c.x * t;
      e[1] += c.y * t;
      e[2] += c.z * t;
    }
    lines.push(`${x} ${y} ${e[0]} ${e[1]} ${e[2]}`);
  }
}
console.log(lines.join('\n'));

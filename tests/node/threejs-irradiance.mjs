// three.js's own evaluation of a LightProbe JSON (texkit's --sh-format
// threejs): for every texel of a W x H lat-long in texkit's openexr frame
// (texel centres on the edges: u = x/(W-1), v = y/(H-1)), the irradiance
// SphericalHarmonics3.getIrradianceAt gives in the direction three.js
// shows that texel at, (x, y, z)_three = (z, y, -x)_texkit (equirectUv).
//   node threejs-irradiance.mjs PROBE.json W H   ->  "x y r g b" lines
import { readFileSync } from 'node:fs';
import { LightProbe, SphericalHarmonics3, Vector3 } from 'three';

const [file, w, h] = process.argv.slice(2);
// As diffuse-convolve(1) documents it: works with three.js with or without
// LightProbe.fromJSON (gone from current releases).
const json = JSON.parse(readFileSync(file, 'utf8'));
const probe = new LightProbe(new SphericalHarmonics3().fromArray(json.sh), json.intensity);
const W = Number(w), H = Number(h), out = new Vector3(), lines = [];
for (let y = 0; y < H; y++) {
  for (let x = 0; x < W; x++) {
    const lon = Math.PI * (1 - 2 * x / (W - 1)), lat = Math.PI * (0.5 - y / (H - 1));
    const d = [Math.sin(lon) * Math.cos(lat), Math.sin(lat), Math.cos(lon) * Math.cos(lat)];
    probe.sh.getIrradianceAt(new Vector3(d[2], d[1], -d[0]), out);
    out.multiplyScalar(probe.intensity);
    lines.push(`${x} ${y} ${out.x} ${out.y} ${out.z}`);
  }
}
console.log(lines.join('\n'));

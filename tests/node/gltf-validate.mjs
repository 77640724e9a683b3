// Khronos's glTF Validator (npm gltf-validator) on a .gltf or .glb and the
// files it names (read beside it): prints "errors N warnings N infos N" and each
// issue as "severity code pointer message".
//   node gltf-validate.mjs FILE.gltf|FILE.glb
import { readFileSync } from 'node:fs';
import { dirname, resolve } from 'node:path';
import validator from 'gltf-validator';

const file = process.argv[2];
const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), {
  uri: file,
  format: file.endsWith('.glb') ? 'glb' : 'gltf',
  externalResourceFunction: async (uri) =>
    new Uint8Array(readFileSync(resolve(dirname(file), decodeURIComponent(uri)))),
});
const { numErrors, numWarnings, numInfos, messages } = report.issues;
console.log(`errors ${numErrors} warnings ${numWarnings} infos ${numInfos}`);
for (const m of messages)
  console.log(`${['error', 'warning', 'info', 'hint'][m.severity]} ${m.code} ${m.pointer ?? ''} ${m.message}`);

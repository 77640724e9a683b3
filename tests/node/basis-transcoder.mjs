// Basis Universal's transcoder as three.js ships it for KTX2Loader (npm
// three, examples/jsm/libs/basis), loaded in node: the transcoder is an
// Emscripten script written for a browser's worker (three's package is
// ESM, so require cannot take it), run here as a function giving its BASIS
// factory, the .wasm bytes handed over.
//   import { loadBasisTranscoder } from './basis-transcoder.mjs';
//   const basis = await loadBasisTranscoder();   // basis.KTX2File ...
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';

export async function loadBasisTranscoder() {
  const require = createRequire(import.meta.url);
  const dir = require.resolve('three/examples/jsm/libs/basis/basis_transcoder.js').replace(/[^/]*$/, '');
  const BASIS = new Function('require', '__dirname', '__filename',
    readFileSync(dir + 'basis_transcoder.js', 'utf8') + '\nreturn BASIS;')(require, dir, dir + 'basis_transcoder.js');
  const basis = await BASIS({ wasmBinary: readFileSync(dir + 'basis_transcoder.wasm') });
  basis.initializeBasis();
  return basis;
}

// Draco (KHR_draco_mesh_compression, texforge optimize --geometry draco) for the viewer and the
// embed: three's DRACOLoader with the decoder texforge writes beside the page only for Draco GLBs
// (draco/draco_wasm_wrapper.js + draco/draco_decoder.wasm, from the npm package three, embedded
// in the texforge binary at build time). GLTFLoader asks for it only when a primitive is Draco, so
// a meshopt or plain GLB fetches nothing more.
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';

// `base`: the folder the model came from (the draco/ folder lies beside it). `loadBytes(url)`, when
// given, replaces the loader's fetch of the two decoder files (the embed: from file:// it loads
// FILE.js, the bytes as a classic script); it resolves to an ArrayBuffer.
export function dracoLoader(base, loadBytes = null) {
  const loader = new DRACOLoader().setDecoderPath(new URL('draco/', base).href);
  loader.setWorkerLimit(1);  // one model, a few primitives: one worker (each compiles the wasm again)
  if (loadBytes) {
    // DRACOLoader fetches its decoder through _loadLibrary(url, 'text' | 'arraybuffer') (three r187;
    // tests/e2e/viewer_optimized.mjs loads a Draco GLB from file:// through it).
    loader._loadLibrary = (url, type) => loadBytes(url).then((b) => (type === 'text' ? new TextDecoder().decode(b) : b));
  }
  return loader;
}

// bench/web: renders GLBs in three.js (GLTFLoader + MeshoptDecoder + DRACOLoader) at 8 views framed on a
// reference GLB and returns per-view PSNR against it (pixels covered by either render).
// Bundled by web_size.sh with esbuild; driven by render.mjs through playwright-core.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';

const W = 768, H = 768;
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true, alpha: true });
renderer.setPixelRatio(1);
renderer.setSize(W, H);
renderer.setClearColor(0x000000, 0);
document.body.appendChild(renderer.domElement);
// Draco: web_size.sh copies three's draco_wasm_wrapper.js + draco_decoder.wasm beside the GLBs.
const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).setDRACOLoader(new DRACOLoader().setDecoderPath('/'));

function cameras(box) {
  const c = box.getCenter(new THREE.Vector3()), r = box.getSize(new THREE.Vector3()).length() / 2;
  const fov = 35, d = r / Math.sin((fov / 2) * Math.PI / 180) * 1.05;
  const out = [];
  for (let i = 0; i < 8; ++i) {
    const az = (i % 4) * Math.PI / 2 + (i >= 4 ? Math.PI / 4 : 0), el = (i >= 4 ? -20 : 25) * Math.PI / 180;
    const cam = new THREE.PerspectiveCamera(fov, W / H, d / 100, d * 10);
    cam.position.set(c.x + d * Math.cos(el) * Math.sin(az), c.y + d * Math.sin(el), c.z + d * Math.cos(el) * Math.cos(az));
    cam.lookAt(c);
    out.push(cam);
  }
  return out;
}

function renderViews(model, cams) {
  const scene = new THREE.Scene();
  scene.add(model);
  scene.add(new THREE.AmbientLight(0xffffff, 1.0));
  const light = new THREE.DirectionalLight(0xffffff, 2.0);
  scene.add(light);
  const gl = renderer.getContext();
  return cams.map((cam) => {
    light.position.copy(cam.position);
    renderer.render(scene, cam);
    const px = new Uint8Array(W * H * 4);
    gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
    return px;
  });
}

function psnr(a, b) {
  let se = 0, n = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (a[i + 3] === 0 && b[i + 3] === 0) continue;
    for (let k = 0; k < 3; ++k) { const d = a[i + k] - b[i + k]; se += d * d; }
    n += 3;
  }
  return n === 0 ? Infinity : 10 * Math.log10(255 * 255 / (se / n));
}

window.run = async (ref, others) => {
  const r = (await loader.loadAsync(ref)).scene;
  const box = new THREE.Box3().setFromObject(r);
  const cams = cameras(box);
  const refPix = renderViews(r, cams);
  const out = {};
  for (const url of others) {
    try {
      const s = (await loader.loadAsync(url)).scene;
      const pix = renderViews(s, cams);
      const per = pix.map((p, i) => psnr(refPix[i], p));
      out[url] = { psnr_mean: per.reduce((x, y) => x + y, 0) / per.length, psnr_min: Math.min(...per), per_view: per };
    } catch (e) {
      out[url] = { error: String(e) };
    }
  }
  return out;
};
window.ready = true;

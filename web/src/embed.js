// texforge embed: <texforge-model>, a custom element a shop drops into a page (written by
// `texforge view MODEL --export DIR --embed`, bundled with three.js into texforge-embed.js).
//
//   <texforge-model src="model.glb" poster="poster.png" alt="A ceramic cow" camera-orbit="30 20 1.1"
//                   auto-rotate background="#ffffff" loading="lazy" presentation="views.json">
//     <img slot="poster" src="poster.png" alt="A ceramic cow">   <!-- shown before the script runs -->
//   </texforge-model>
//
// Attributes:
//   src            the GLB (KHR_mesh_quantization, EXT_meshopt_compression and KHR_draco_mesh_compression
//                  are decoded; Draco with draco/draco_wasm_wrapper.js + draco_decoder.wasm (+ .js copies)
//                  beside the GLB, which texforge view --embed writes for a Draco GLB)
//   poster         image shown until the first 3D frame (texforge writes it with `texforge render`
//                  from the same camera, so the swap does not jump); a slotted <img slot="poster"> wins
//   alt            text alternative: aria-label of the element (role="img")
//   camera-orbit   "AZ EL DIST": degrees around +Y from +Z, degrees up, distance as a multiple of
//                  the distance at which the bounding box fits (texforge render --view's convention)
//   field-of-view  vertical, degrees (default 40, as texforge render)
//   auto-rotate    turn slowly until the user touches the model (value: degrees per second, default 20)
//   background     CSS colour behind the model (default #ffffff)
//   loading        lazy (default: load when scrolled near the viewport) | eager
//   lighting       auto (default: unlit when the model has a texture or vertex colours, i.e. the
//                  colours as photographed; studio otherwise) | unlit | studio
//   presentation   views.json of the photographed views: resting the model near one shows the photo
//
// From file:// (a page opened from disk) browsers refuse fetch() of the files beside it; then the
// element loads SRC.js instead (a classic <script> that hands the bytes over, base64), which
// texforge writes next to each file. Without it the element says so in the page.
//
// Keyboard (the element is focusable, with a visible focus ring): arrows rotate, + / - zoom,
// Home or R goes back to camera-orbit.
//
// State for tests and scripts: el.state (idle | loading | ready | error), el.progress (0..1, -1
// unknown), el.frames, el.cameraOrbit ({az, el, dist}), el.error, el.snappedView, el.snapTo(i); events
// texforge-progress, texforge-load, texforge-error; data-state on the element.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { RoomEnvironment } from 'three/addons/environments/RoomEnvironment.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { dracoLoader } from './draco.js';
import { viewPose, nearestView, photoProjection, blendProjection, smoothstep, smoothNormalsByPosition } from './presentation.js';
import { parseOrbit, fittingDistance, orbitDirection, base64ToBytes } from './embed_math.js';

const SNAP_MS = 450;
const REST_MS = 250;  // no camera change for this long after a drag = at rest

// ---- file:// data scripts: SRC.js calls texforgeData(document.currentScript.src, base64) ----
const pendingData = new Map();  // absolute script URL -> { resolve, reject }
window.texforgeData = (url, payload) => {
  const p = pendingData.get(url);
  if (p) { pendingData.delete(url); p.resolve(payload); }
};

const dataLoads = new Map();  // absolute script URL -> its promise (several elements may show one model)
function loadDataScript(url) {
  const abs = new URL(url, document.baseURI).href;
  if (!dataLoads.has(abs)) dataLoads.set(abs, loadDataScriptOnce(abs));
  return dataLoads.get(abs);
}

function loadDataScriptOnce(url) {
  return new Promise((resolve, reject) => {
    const s = document.createElement('script');
    s.src = url;
    pendingData.set(s.src, { resolve, reject });
    s.onerror = () => { pendingData.delete(s.src); reject(new Error('missing')); };
    s.onload = () => {
      if (pendingData.has(s.src)) { pendingData.delete(s.src); reject(new Error(url + ' did not call texforgeData')); }
    };
    document.head.appendChild(s);
  });
}

const fromFile = () => location.protocol === 'file:';
const whyFile = (url) => `This page was opened from a file (file://), where browsers do not let a page read ` +
  `${url} beside it, and ${url}.js (the same bytes as a script, which texforge view --embed writes) is missing. ` +
  `Open the page through a web server, or copy ${url}.js next to it.`;

// Bytes of `url`: fetch() with progress over http(s), the data script from file://.
async function loadBytes(url, onProgress) {
  if (fromFile()) {
    onProgress(-1);
    let b64;
    try { b64 = await loadDataScript(url + '.js'); } catch (e) { throw new Error(whyFile(url)); }
    return base64ToBytes(b64).buffer;
  }
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  const total = Number(r.headers.get('content-length')) || 0;
  if (!r.body || !total) { onProgress(-1); return await r.arrayBuffer(); }
  const reader = r.body.getReader();
  const out = new Uint8Array(total);
  let got = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (got + value.length > out.length) throw new Error(`${url}: more bytes than its Content-Length`);
    out.set(value, got);
    got += value.length;
    onProgress(got / total);
  }
  return out.buffer.slice(0, got);
}

async function loadJson(url) {
  if (fromFile()) {
    let text;
    try { text = await loadDataScript(url + '.js'); } catch (e) { throw new Error(whyFile(url)); }
    return JSON.parse(new TextDecoder().decode(base64ToBytes(text)));
  }
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r.json();
}

const STYLE = `
:host { display: block; position: relative; width: 100%; aspect-ratio: 4 / 3; overflow: hidden; contain: content;
        background: var(--tf-background, #fff); outline: none; }
:host(:focus-visible) { outline: 3px solid #1a73e8; outline-offset: 2px; }
canvas { position: absolute; inset: 0; width: 100%; height: 100%; display: block; touch-action: none; outline: none; }
.layer { position: absolute; inset: 0; width: 100%; height: 100%; pointer-events: none; transition: opacity 0.3s ease; }
#poster-layer ::slotted(img), #poster { width: 100%; height: 100%; object-fit: contain; display: block; }
.hidden { opacity: 0; }
#photo { object-fit: contain; opacity: 0; }
#photo.shown { opacity: 1; }
#progress { position: absolute; left: 0; right: 0; bottom: 0; height: 4px; background: rgba(0,0,0,0.12); }
#progress[hidden] { display: none; }
#bar { height: 100%; width: 0; background: #1a73e8; transition: width 0.1s linear; }
#progress.indeterminate #bar { width: 30%; animation: tf-slide 1.1s ease-in-out infinite; }
@keyframes tf-slide { from { margin-left: -30%; } to { margin-left: 100%; } }
#message { position: absolute; left: 8px; right: 8px; bottom: 10px; padding: 6px 8px; font: 13px/1.4 system-ui, sans-serif;
           color: #900; background: rgba(255,255,255,0.92); border-radius: 4px; }
#message:empty { display: none; }
`;

class TexforgeModel extends HTMLElement {
  static get observedAttributes() { return ['alt', 'background', 'auto-rotate', 'camera-orbit', 'poster']; }

  constructor() {
    super();
    const root = this.attachShadow({ mode: 'open' });
    root.innerHTML = `<style>${STYLE}</style>
      <canvas part="canvas"></canvas>
      <img id="photo" class="layer" part="photo" alt="">
      <div id="poster-layer" class="layer" part="poster"><slot name="poster"><img id="poster" alt=""></slot></div>
      <div id="progress" part="progress" role="progressbar" aria-valuemin="0" aria-valuemax="100" hidden><div id="bar"></div></div>
      <div id="message" part="message" role="status"></div>`;
    this.$ = (id) => root.getElementById(id);
    this._state = 'idle';
    this._progress = 0;
    this._frames = 0;
    this._error = '';
    this._visible = false;
    this._snapped = -1;
    this.addEventListener('keydown', (e) => this._key(e));
  }

  get state() { return this._state; }
  get progress() { return this._progress; }
  get frames() { return this._frames; }
  get error() { return this._error; }
  get snappedView() { return this._snapped; }
  get cameraOrbit() {
    if (!this._controls) return null;
    const off = this._camera.position.clone().sub(this._controls.target);
    const d = off.length();
    return {
      az: THREE.MathUtils.radToDeg(Math.atan2(off.x, off.z)),
      el: THREE.MathUtils.radToDeg(Math.asin(THREE.MathUtils.clamp(off.y / d, -1, 1))),
      dist: d / this._fit,
    };
  }

  // Moves onto photographed view i and shows its photo (scripts, tests); false when there is none.
  snapTo(i) {
    if (!this._controls || !(i >= 0 && i < this._views.length)) return false;
    this._interactionStart();
    this._startSnap(i);
    this._kick();
    return true;
  }

  connectedCallback() {
    if (!this.hasAttribute('tabindex')) this.tabIndex = 0;
    if (!this.hasAttribute('role')) this.setAttribute('role', 'img');
    this.attributeChangedCallback();
    this._setState(this._state);
    this._io = new IntersectionObserver((entries) => {
      for (const e of entries) {
        this._visible = e.isIntersecting;
        if (e.isIntersecting && this._state === 'idle') this._load();
        if (e.isIntersecting) this._kick();
      }
    }, { rootMargin: '200px' });
    this._io.observe(this);
    if ((this.getAttribute('loading') || 'lazy') === 'eager' && this._state === 'idle') this._load();
  }

  disconnectedCallback() {
    if (this._io) this._io.disconnect();
    this._visible = false;
  }

  attributeChangedCallback() {
    const alt = this.getAttribute('alt');
    if (alt !== null) this.setAttribute('aria-label', alt);
    const bg = this.getAttribute('background') || '#ffffff';
    this.style.setProperty('--tf-background', bg);
    if (this._renderer) this._renderer.setClearColor(new THREE.Color(bg));
    const poster = this.getAttribute('poster');
    if (poster) this.$('poster').src = poster;
    if (this._controls) this._applyAutoRotate();
    this._kick();
  }

  _setState(s) {
    this._state = s;
    this.dataset.state = s;
  }

  _setProgress(p) {
    this._progress = p;
    const bar = this.$('progress');
    bar.hidden = false;
    bar.classList.toggle('indeterminate', p < 0);
    if (p >= 0) {
      this.$('bar').style.width = `${Math.round(p * 100)}%`;
      bar.setAttribute('aria-valuenow', String(Math.round(p * 100)));
    }
    this.dispatchEvent(new CustomEvent('texforge-progress', { detail: { progress: p } }));
  }

  _fail(message) {
    this._error = message;
    this.$('message').textContent = message;
    this.$('progress').hidden = true;
    this._setState('error');
    this.dispatchEvent(new CustomEvent('texforge-error', { detail: { message } }));
    console.warn('texforge-model: ' + message);
  }

  async _load() {
    const src = this.getAttribute('src');
    if (!src) { this._fail('no src attribute: give the GLB to show'); return; }
    this._setState('loading');
    this._setProgress(0);
    let gltf, views = null;
    try {
      const pres = this.getAttribute('presentation');
      const [bytes, vj] = await Promise.all([
        loadBytes(src, (p) => this._setProgress(p)),
        pres ? loadJson(pres).catch((e) => { console.warn('texforge-model: ' + e.message); return null; }) : null,
      ]);
      views = vj;
      const base = new URL(src, document.baseURI).href.replace(/[^/]*$/, '');
      const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).setDRACOLoader(dracoLoader(base, (u) => loadBytes(u, () => {})));
      gltf = await new Promise((resolve, reject) => loader.parse(bytes, base, resolve, reject));
    } catch (e) {
      this._fail(e && e.message ? e.message : String(e));
      return;
    }
    try {
      this._setup(gltf.scene, views);
    } catch (e) {  // no WebGL (old or locked-down browsers): the poster stays, with the reason
      this._renderer = null;
      this._controls = null;
      this._fail('cannot show the 3D model here: ' + (e && e.message ? e.message : e));
    }
  }

  _setup(model, views) {
    const canvas = this.shadowRoot.querySelector('canvas');
    const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.outputColorSpace = THREE.SRGBColorSpace;
    renderer.setClearColor(new THREE.Color(this.getAttribute('background') || '#ffffff'));
    this._renderer = renderer;
    const scene = new THREE.Scene();
    this._scene = scene;
    const camera = new THREE.PerspectiveCamera(Number(this.getAttribute('field-of-view')) || 40, 1, 0.01, 100);
    this._camera = camera;
    scene.add(camera);
    scene.add(model);

    // Materials: "auto" shows a textured (or vertex-coloured) model unlit, as photographed and as
    // texforge render's poster shows it; an untextured one under studio light.
    let coloured = false;
    model.traverse((o) => {
      if (!o.isMesh) return;
      if (!o.geometry.attributes.normal) smoothNormalsByPosition(o.geometry);
      const m = o.material;
      if (m.map || o.geometry.attributes.color) coloured = true;
    });
    const lighting = this.getAttribute('lighting') || 'auto';
    const unlit = lighting === 'unlit' || (lighting === 'auto' && coloured);
    if (unlit) {
      model.traverse((o) => {
        if (!o.isMesh || o.material.isMeshBasicMaterial) return;
        const m = o.material;
        o.material = new THREE.MeshBasicMaterial({
          map: m.map, color: m.color, vertexColors: !!o.geometry.attributes.color, side: m.side,
          transparent: m.transparent, opacity: m.opacity, alphaTest: m.alphaTest,
        });
      });
    } else {
      const pmrem = new THREE.PMREMGenerator(renderer);
      scene.environment = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
      pmrem.dispose();
      const light = new THREE.DirectionalLight(0xffffff, 0.6);
      light.position.set(1, 1, 1);
      camera.add(light);
    }
    this.dataset.lighting = unlit ? 'unlit' : 'studio';

    this._box = new THREE.Box3().setFromObject(model);
    if (this._box.isEmpty()) this._box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
    const controls = new OrbitControls(camera, canvas);
    controls.enableDamping = true;
    controls.dampingFactor = 0.12;
    controls.screenSpacePanning = true;
    this._controls = controls;
    this._views = views && Array.isArray(views.views) ? views.views : [];
    this._poses = this._views.map(viewPose);
    this._snapDegrees = views && typeof views.snap_degrees === 'number' ? views.snap_degrees : 8;
    controls.addEventListener('start', () => this._interactionStart());
    controls.addEventListener('change', () => { this._lastChange = performance.now(); this._kick(); });
    controls.addEventListener('end', () => { this._lastChange = performance.now(); this._settling = true; this._kick(); });

    this._resize();
    new ResizeObserver(() => { this._resize(); this._kick(); }).observe(this);
    this._home();
    this._applyAutoRotate();
    this._firstFrame = true;
    this._setState('ready');
    this._kick();
  }

  _applyAutoRotate() {
    const a = this.getAttribute('auto-rotate');
    const on = a !== null && a !== 'false' && !this._touched;
    this._controls.autoRotate = on;
    // OrbitControls.update(dt): autoRotateSpeed 2 = 30 s per turn (12 deg/s).
    this._controls.autoRotateSpeed = on ? (Number(a) > 0 ? Number(a) : 20) / 6 : 0;
    this._kick();
  }

  _interactionStart() {
    this._touched = true;
    this._controls.autoRotate = false;
    this._leavePhoto();
    this._settling = false;
  }

  _resize() {
    if (!this._renderer) return;
    const w = Math.max(1, this.clientWidth), h = Math.max(1, this.clientHeight);
    this._renderer.setSize(w, h, false);
    this._camera.aspect = w / h;
    this._updateProjection();
  }

  _updateProjection() {
    const c = this._camera;
    const d = c.position.distanceTo(this._controls ? this._controls.target : new THREE.Vector3());
    const r = this._box.getBoundingSphere(new THREE.Sphere()).radius || 1;
    c.near = Math.max(d - r * 4, d * 0.001, r * 0.01);
    c.far = d + r * 8;
    if (this._snapped >= 0) {
      const m = photoProjection(this._views[this._snapped], Math.max(1, this.clientWidth), Math.max(1, this.clientHeight), c.near, c.far);
      c.projectionMatrix.copy(m);
      c.projectionMatrixInverse.copy(m).invert();
    } else {
      c.updateProjectionMatrix();
    }
  }

  // The camera-orbit view, placed exactly like texforge render's orbit camera (so the poster
  // written by it and the first 3D frame agree).
  _home() {
    const [az, el, dist] = parseOrbit(this.getAttribute('camera-orbit'));
    const c = this._camera;
    const dir = orbitDirection(az, el);
    const ty = Math.tan(THREE.MathUtils.degToRad(c.fov / 2)), tx = ty * c.aspect;
    const center = this._box.getCenter(new THREE.Vector3());
    this._fit = fittingDistance(this._box, center, dir, tx, ty);
    this._leavePhoto();
    c.up.set(0, 1, 0);
    c.position.copy(center).addScaledVector(new THREE.Vector3(dir[0], dir[1], dir[2]), this._fit * dist);
    this._controls.target.copy(center);
    c.lookAt(center);
    this._updateProjection();
    this._controls.update();
  }

  // ---- keyboard ----
  _key(e) {
    if (!this._controls) return;
    const c = this._camera, t = this._controls.target;
    const off = c.position.clone().sub(t);
    const up = c.up.clone().normalize();
    let handled = true;
    if (e.key === 'ArrowLeft' || e.key === 'ArrowRight') {
      off.applyAxisAngle(up, THREE.MathUtils.degToRad(e.key === 'ArrowLeft' ? -15 : 15));
    } else if (e.key === 'ArrowUp' || e.key === 'ArrowDown') {
      const right = new THREE.Vector3().crossVectors(up, off).normalize();
      const next = off.clone().applyAxisAngle(right, THREE.MathUtils.degToRad(e.key === 'ArrowUp' ? -10 : 10));
      if (Math.abs(next.clone().normalize().dot(up)) < 0.995) off.copy(next);  // not over the pole
    } else if (e.key === '+' || e.key === '=') {
      off.multiplyScalar(1 / 1.2);
    } else if (e.key === '-' || e.key === '_') {
      off.multiplyScalar(1.2);
    } else if (e.key === 'Home' || e.key === 'r' || e.key === 'R') {
      this._interactionStart();
      this._home();
      this._extraFrames = 3;
      this._kick();
      e.preventDefault();
      return;
    } else {
      handled = false;
    }
    if (!handled) return;
    e.preventDefault();
    this._interactionStart();
    c.position.copy(t).add(off);
    this._controls.update();
    this._updateProjection();
    this._lastChange = performance.now();
    this._settling = true;
    this._kick();
  }

  // ---- presentation mode: at rest near a photographed view, move onto it and show the photo ----
  _checkRest(now) {
    if (!this._settling || now - (this._lastChange || 0) < REST_MS) return;
    this._settling = false;
    if (!this._poses.length) return;
    const near = nearestView(this._controls.target, this._camera.position, this._poses);
    if (near.index >= 0 && near.degrees <= this._snapDegrees) this._startSnap(near.index);
  }

  _startSnap(index) {
    const view = this._views[index], pose = this._poses[index];
    const base = new URL(this.getAttribute('presentation'), document.baseURI);
    const photo = this.$('photo');
    const src = new URL(view.photo, base).href;
    if (photo.src !== src) photo.src = src;
    const c = this._camera;
    this._snap = { t0: performance.now(), pose, view, index, fromPos: c.position.clone(), fromQuat: c.quaternion.clone(),
      fromProj: c.projectionMatrix.clone(), ready: false };
    const s = this._snap;
    photo.decode().then(() => { s.ready = true; this._kick(); }, () => { s.ready = 'failed'; this._kick(); });
  }

  _stepSnap(now) {
    const s = this._snap, c = this._camera;
    const t = smoothstep((now - s.t0) / SNAP_MS);
    c.position.lerpVectors(s.fromPos, s.pose.position, t);
    c.quaternion.slerpQuaternions(s.fromQuat, s.pose.quaternion, t);
    c.updateMatrixWorld();
    const m = blendProjection(s.fromProj,
      photoProjection(s.view, Math.max(1, this.clientWidth), Math.max(1, this.clientHeight), c.near, c.far), t);
    c.projectionMatrix.copy(m);
    c.projectionMatrixInverse.copy(m).invert();
    if (t < 1 || !s.ready) return true;
    this._snap = null;
    if (s.ready === 'failed') { this._updateProjection(); return false; }
    const toCenter = this._box.getCenter(new THREE.Vector3()).sub(s.pose.position);
    this._controls.target.copy(s.pose.position).addScaledVector(s.pose.forward, Math.max(toCenter.dot(s.pose.forward), 1e-3));
    this._snapped = s.index;
    this.$('photo').classList.add('shown');
    this.dataset.snappedView = String(s.index);
    return false;
  }

  _leavePhoto() {
    this._snap = null;
    if (this._snapped < 0) return;
    this._snapped = -1;
    this.$('photo').classList.remove('shown');
    this.dataset.snappedView = '-1';
    this._updateProjection();
  }

  // ---- rendering: frames only while visible and something moves ----
  _kick() {
    if (this._raf || !this._renderer || !this._visible) return;
    this._raf = requestAnimationFrame((now) => this._frame(now));
  }

  _frame(now) {
    this._raf = 0;
    const last = this._lastFrame;
    this._lastFrame = now;
    let moving = false;
    if (this._snap) moving = this._stepSnap(now);
    else if (this._snapped < 0) {
      // Auto-rotation by time, not frames (a slow machine turns as fast, in bigger steps).
      const dt = last ? Math.min(0.25, (now - last) / 1000) : 1 / 60;
      moving = this._controls.update(this._controls.autoRotate ? dt : null) || this._controls.autoRotate;
      this._updateProjection();
      this._checkRest(now);
      if (this._settling) moving = true;
    }
    if (this._extraFrames > 0) { this._extraFrames--; moving = true; }
    this._renderer.render(this._scene, this._camera);
    this._frames++;
    if (this._firstFrame) {
      this._firstFrame = false;
      this.$('poster-layer').classList.add('hidden');
      this.$('progress').hidden = true;
      this.dispatchEvent(new CustomEvent('texforge-load'));
      moving = true;  // one more frame: damping settles
    }
    if (moving || this._snap) this._kick();
    else this._lastFrame = 0;  // idle: the next frame starts a new time step
  }
}

if (!customElements.get('texforge-model')) customElements.define('texforge-model', TexforgeModel);

// texforge viewer: a GLB with orbit/zoom/pan, material and lighting toggles, and presentation
// mode (the original photo replaces the 3D view whenever the user leaves the model at rest near a
// photographed viewpoint). Served by `texforge view`; the files it loads are model.glb and
// views.json (see src/web/site.hpp) next to index.html.
//
// `texforge map` serves views.json as {"mode": "map"}: the page then runs map.js (mapping mode)
// instead of the viewer.
//
// State for tests and scripts: window.__viewer (live getters) and data-* attributes on <body>.
//   state: loading | orbit | settling | snapping | photo | error
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';  // texforge optimize / --web GLBs
import { dracoLoader } from './draco.js';  // texforge optimize --geometry draco
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { RoomEnvironment } from 'three/addons/environments/RoomEnvironment.js';
import {
  viewPose, nearestView, viewpointAngle, photoProjection, blendProjection, smoothstep, smoothNormalsByPosition,
  hasDistortion, undistortPixels, borderColour, parseStartView,
} from './presentation.js';
import { startMap } from './map.js';

const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);
const canvas = $('view');
const photoEl = $('photo');
const statusEl = $('status');
const BACKGROUND = 0xe8e8e8;
const SNAP_MS = 450;          // camera animation onto a photographed viewpoint
const REST_MS = 150;          // milliseconds without input or camera motion that count as "at rest"
const REST_EPSILON = 1e-5;    // radians per frame (and relative distance) below which it is still

const v = {
  state: 'loading', snappedView: -1, mode: 'textured', wireframe: false, normalMap: true,
  lighting: 'studio', presentation: params.get('present') !== '0', ready: false,
  views: [], snapDegrees: 8, rests: 0, lastRest: null, maps: {}, error: '',
  // look (issue 14): photoTextured (photos served, or an unlit material), ui 'full' | 'minimal',
  // background [r,g,b] of the 3D view (the photos' own when they have a uniform one).
  photoTextured: false, ui: params.get('ui') || 'full', background: [232, 232, 232], startView: null,
};

// ---- renderer, scene, camera, controls ----
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.outputColorSpace = THREE.SRGBColorSpace;
// ?tonemap=neutral|aces|agx: a tone-mapping curve (measured against the unlit default, bench/RESULTS.md).
renderer.toneMapping = { neutral: THREE.NeutralToneMapping, aces: THREE.ACESFilmicToneMapping, agx: THREE.AgXToneMapping }[
  params.get('tonemap')] || THREE.NoToneMapping;
const scene = new THREE.Scene();
scene.background = new THREE.Color(BACKGROUND);
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
scene.add(camera);  // lights of some presets ride with the camera
let controls = null;
let model = null;
let sphere = new THREE.Sphere(new THREE.Vector3(), 1);
let poses = [];
let home = null;  // { position, target }

function setState(s) {
  v.state = s;
  document.body.dataset.state = s;
  document.body.dataset.snappedView = String(v.snappedView);
}

function fail(message) {
  v.error = message;
  statusEl.textContent = message;
  setState('error');
  console.error(message);
}

// ---- materials: each mesh keeps its original material; the modes derive from it ----
const meshes = [];  // { mesh, original, derived: {mode: material} }
const grey = new THREE.MeshStandardMaterial({ color: 0xb8b8b8, roughness: 0.65, metalness: 0 });

// The 'photo' lighting ("As photographed") draws the base colour unlit: a photo texture already
// holds the photo's shading, and any light on top of it shades it twice (measured in
// bench/RESULTS.md, "Viewer look": PSNR at each photographed camera).
function unlitFrom(o) {
  return new THREE.MeshBasicMaterial({
    map: o.map || null, color: o.color ? o.color.clone() : 0xffffff, side: o.side, transparent: o.transparent,
    opacity: o.opacity, alphaTest: o.alphaTest, vertexColors: o.vertexColors,
  });
}

function derivedMaterial(entry, mode) {
  const o = entry.original;
  const unlit = mode === 'textured' && v.lighting === 'photo';
  const key = mode + (v.normalMap ? '+n' : '') + (unlit ? '+u' : '');
  if (entry.derived[key]) return entry.derived[key];
  let m;
  if (unlit) {
    m = o.isMeshBasicMaterial ? o.clone() : unlitFrom(o);
  } else if (mode === 'textured') {
    m = o.clone();
    if (!v.normalMap) m.normalMap = null;
    // three.js's GLTFLoader turns on flat shading for a primitive without NORMAL; the viewer
    // computes smooth normals for those (main), so no derived material keeps it.
    m.flatShading = false;
  } else if (mode === 'shaded') {
    m = grey.clone();
    m.side = o.side;
    if (v.normalMap && o.normalMap) { m.normalMap = o.normalMap; m.normalScale = o.normalScale; }
  } else {
    const map = mode === 'texture' ? o.map : mode === 'occlusion' ? o.aoMap : o.normalMap;
    m = new THREE.MeshBasicMaterial({ map: map || null, color: map ? 0xffffff : 0x808080, side: o.side });
  }
  m.flatShading = false;
  m.needsUpdate = true;
  entry.derived[key] = m;
  return m;
}

function applyMaterials() {
  if (v.lighting === 'photo' && v.mode !== 'textured' && !scene.environment) scene.environment = roomEnvironment();
  for (const e of meshes) {
    const m = derivedMaterial(e, v.mode);
    m.wireframe = v.wireframe;
    e.mesh.material = m;
  }
  document.body.dataset.mode = v.mode;
  document.body.dataset.wireframe = v.wireframe ? '1' : '0';
  document.body.dataset.normalMap = v.normalMap ? '1' : '0';
}

// ---- lighting presets ----
let lights = [];
let roomEnv = null;
function roomEnvironment() {
  if (!roomEnv) {
    const pmrem = new THREE.PMREMGenerator(renderer);
    roomEnv = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
    pmrem.dispose();
  }
  return roomEnv;
}
const keyTarget = new THREE.Object3D();
keyTarget.position.set(0, 0, -1);
camera.add(keyTarget);
function applyLighting(name) {
  for (const l of lights) l.parent.remove(l);
  lights = [];
  scene.environment = null;
  scene.environmentIntensity = 1;
  const add = (l, parent = scene) => { parent.add(l); lights.push(l); return l; };
  if (name !== 'studio' && name !== 'daylight' && name !== 'dramatic' && name !== 'flat') name = 'photo';
  // photo: the textured mode is unlit (derivedMaterial); the other modes are lit as in Studio.
  if (name === 'studio' || name === 'photo') {
    // The room (a PMREM: seconds on a software GL) only when something lit shows: "As photographed"
    // draws the textured mode unlit, so a photo-textured asset opens without it (applyMaterials
    // adds it when another mode is chosen).
    if (name === 'studio' || v.mode !== 'textured') scene.environment = roomEnvironment();
    // A key light from the upper right, fixed to the camera (its target too, so the direction
    // does not depend on where the model sits): strong enough that a normal map shows (look,
    // issue 14: the e2e test toggles a baked one under this default light), over a dimmer room.
    scene.environmentIntensity = 0.45;
    const key = add(new THREE.DirectionalLight(0xffffff, 1.6), camera);
    key.position.set(2, 1.2, -0.3);
    key.target = keyTarget;
  } else if (name === 'daylight') {
    add(new THREE.HemisphereLight(0xdde8ff, 0x5a4a3a, 1.6));
    add(new THREE.DirectionalLight(0xfff2dd, 2.2), camera).position.set(-1, 2, 1.5);
  } else if (name === 'dramatic') {
    add(new THREE.AmbientLight(0xffffff, 0.12));
    add(new THREE.DirectionalLight(0xffffff, 3.5), camera).position.set(3, 1, 0.5);
  } else {  // flat: the colours as they are
    add(new THREE.AmbientLight(0xffffff, 3.0));
  }
  v.lighting = name;
  document.body.dataset.lighting = name;
  if (meshes.length) applyMaterials();
}

// ---- camera framing ----
function nearFar(distance) {
  camera.near = Math.max(sphere.radius * 0.01, distance - sphere.radius * 4) ;
  camera.near = Math.max(camera.near, distance * 0.001);
  camera.far = distance + sphere.radius * 8;
}

function restoreOrbitProjection() {
  camera.aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  nearFar(camera.position.distanceTo(controls.target));
  camera.updateProjectionMatrix();
}

// Unit direction from the model to the eye at azimuth az (degrees around the orbit up axis, 0 at
// the first photo or else glTF's front +Z, the same as __viewer.azimuth) and elevation el.
function orbitDirection(az, el) {
  const up = camera.up.clone().normalize();
  const ref = (poses.length ? poses[0].position.clone().sub(sphere.center) : new THREE.Vector3(0, 0, 1)).projectOnPlane(up);
  if (ref.lengthSq() < 1e-12) ref.set(1, 0, 0).projectOnPlane(up);
  ref.normalize();
  const side = new THREE.Vector3().crossVectors(up, ref);
  const a = THREE.MathUtils.degToRad(az), e = THREE.MathUtils.degToRad(el);
  return ref.multiplyScalar(Math.cos(a) * Math.cos(e)).addScaledVector(side, Math.sin(a) * Math.cos(e)).addScaledVector(up, Math.sin(e));
}

function homeView() {
  let dir;
  const start = parseStartView(params.get('view') || v.startView, v.views);
  if (start && start.orbit) {
    dir = orbitDirection(start.orbit[0], start.orbit[1]);
  } else if (poses.length) {
    dir = new THREE.Vector3().subVectors(poses[0].position, sphere.center).normalize();
  } else {  // glTF front (+Z), 30 deg to the right, 20 deg up
    dir = new THREE.Vector3(Math.sin(Math.PI / 6) * Math.cos(Math.PI / 9), Math.sin(Math.PI / 9),
      Math.cos(Math.PI / 6) * Math.cos(Math.PI / 9));
  }
  const aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  const half = THREE.MathUtils.degToRad(camera.fov / 2);
  const halfMin = Math.min(half, Math.atan(Math.tan(half) * aspect));
  const distance = (sphere.radius / Math.sin(halfMin)) * 1.1;
  return { target: sphere.center.clone(), position: sphere.center.clone().addScaledVector(dir, distance) };
}

function goHome() {
  leavePhoto();
  camera.position.copy(home.position);
  controls.target.copy(home.target);
  restoreOrbitProjection();
  controls.update();
  setState('orbit');
}

// Reset: back to the first photo in presentation mode (animated from here), else the home view.
function reset() {
  if (v.presentation && v.views.length) {
    leavePhoto();
    startSnap(0);
  } else {
    goHome();
  }
}

// ---- presentation mode ----
let snap = null;          // the running camera animation onto a photo
let lastMotion = 0, rotated = false, interactionStartEye = null;  // lastMotion: performance.now() of the last input or motion
let interactionStartPos = null, resumeView = -1;  // a click on a photo (no motion) keeps the photo
const lastEye = new THREE.Vector3(), lastQuat = new THREE.Quaternion();

function cameraProjectionFor(view) {
  const d = camera.position.distanceTo(sphere.center);
  nearFar(d);
  return photoProjection(view, canvas.clientWidth, Math.max(1, canvas.clientHeight), camera.near, camera.far);
}

function setProjection(m) {
  camera.projectionMatrix.copy(m);
  camera.projectionMatrixInverse.copy(m).invert();
}

function startSnap(index, animate = true) {
  const view = v.views[index], pose = poses[index];
  v.snappedView = index;
  snap = {
    index, t0: performance.now(), duration: animate ? SNAP_MS : 0,
    fromPos: camera.position.clone(), fromQuat: camera.quaternion.clone(), fromProj: camera.projectionMatrix.clone(),
    pose, view, photoReady: false,
  };
  setState('snapping');
  const s = snap;
  photoUrl(index).then((src) => {
    if (snap !== s) return undefined;
    if (photoEl.src !== src) photoEl.src = src;
    return photoEl.decode().then(() => { s.photoReady = true; });
  }).catch(() => {
    console.warn('photo could not be loaded: ' + view.photo);
    s.photoReady = 'failed';
  });
}

// ---- look (issue 14): the photo as the page shows it ----
// A photo with lens distortion (views.json "dist") is undistorted once into the pinhole image of
// its camera (same fx fy cx cy and size), the image the 3D view draws; others are shown as they are.
const photoUrls = new Map();  // view index -> Promise<url>
function loadImage(url) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error('cannot load ' + url));
    img.src = url;
  });
}
function imagePixels(img, w, h) {
  const c = document.createElement('canvas');
  c.width = w; c.height = h;
  const g = c.getContext('2d', { willReadFrequently: true });
  g.drawImage(img, 0, 0, w, h);
  return g.getImageData(0, 0, w, h);
}
function photoUrl(index) {
  if (photoUrls.has(index)) return photoUrls.get(index);
  const view = v.views[index];
  const url = new URL(view.photo, location.href).href;
  const p = !hasDistortion(view) ? Promise.resolve(url) : loadImage(url).then((img) => {
    const w = view.width, h = view.height;
    const src = imagePixels(img, w, h);
    const out = new ImageData(w, h);
    undistortPixels(src.data, out.data, w, h, view);
    // Where the lens saw nothing: the 3D view's background (one background for photos and 3D).
    for (let o = 0; o < out.data.length; o += 4)
      if (out.data[o + 3] === 0) { out.data[o] = v.background[0]; out.data[o + 1] = v.background[1]; out.data[o + 2] = v.background[2]; out.data[o + 3] = 255; }
    const c = document.createElement('canvas');
    c.width = w; c.height = h;
    c.getContext('2d').putImageData(out, 0, 0);
    return new Promise((resolve) => c.toBlob((b) => resolve(URL.createObjectURL(b)), 'image/png'));
  });
  photoUrls.set(index, p);
  return p;
}

// One background for photos and 3D: when the first photo has a uniform border (a studio or
// turntable backdrop), the 3D view takes its colour, so the view does not flip at each snap.
async function matchPhotoBackground() {
  if (!v.views.length || params.get('background')) return;
  try {
    const view = v.views[0];
    const img = await loadImage(new URL(view.photo, location.href).href);
    const w = Math.min(256, view.width), h = Math.max(1, Math.round((w * view.height) / view.width));
    const c = borderColour(imagePixels(img, w, h).data, w, h);
    if (c) setBackground(c);
  } catch (e) {
    console.warn('background from the photos: ' + e.message);
  }
}
function setBackground(rgb) {
  v.background = rgb;
  scene.background = new THREE.Color().setStyle(`rgb(${rgb[0]},${rgb[1]},${rgb[2]})`);
  document.body.style.background = `rgb(${rgb[0]},${rgb[1]},${rgb[2]})`;
  document.body.dataset.background = rgb.join(',');
}

function stepSnap(now) {
  const s = snap;
  const t = s.duration > 0 ? smoothstep((now - s.t0) / s.duration) : 1;
  camera.position.lerpVectors(s.fromPos, s.pose.position, t);
  camera.quaternion.slerpQuaternions(s.fromQuat, s.pose.quaternion, t);
  camera.updateMatrixWorld();
  setProjection(blendProjection(s.fromProj, cameraProjectionFor(s.view), t));
  if (t < 1 || !s.photoReady) return;
  if (s.photoReady === 'failed') { snap = null; v.snappedView = -1; setState('orbit'); return; }
  // At the photo: show it, and put the orbit target on the camera's axis near the model, so that
  // the next drag orbits the model from here.
  const toCenter = new THREE.Vector3().subVectors(sphere.center, s.pose.position);
  controls.target.copy(s.pose.position).addScaledVector(s.pose.forward, Math.max(toCenter.dot(s.pose.forward), sphere.radius));
  photoEl.classList.add('shown');
  if (v.ui !== 'minimal') statusEl.textContent = `photo ${s.index + 1}/${v.views.length}: ${s.view.name}`;
  snap = null;
  setState('photo');
  prefetchNeighbours(s.index);
}

// The photos next to the one shown are the likeliest next ones: fetch them now (the browser
// caches them), so the crossfade does not wait for a large photo to download.
const prefetched = new Set();
function prefetchNeighbours(index) {
  const n = v.views.length;
  for (const k of [(index + 1) % n, (index + n - 1) % n]) {
    if (prefetched.has(k)) continue;
    prefetched.add(k);
    if (hasDistortion(v.views[k])) photoUrl(k).catch(() => {});
    else new Image().src = new URL(v.views[k].photo, location.href).href;
  }
}

function leavePhoto() {
  snap = null;
  photoEl.classList.remove('shown');
  if (v.state === 'photo' || v.state === 'snapping') {
    v.snappedView = -1;
    restoreOrbitProjection();
    statusEl.textContent = '';
  }
}

function viewAngles() {
  return poses.map((p, index) => ({ index, degrees: viewpointAngle(controls.target, camera.position, p.position) }));
}

// Called each frame while settling: once the camera stops moving, snap if near a photo.
function checkRest() {
  const moved = camera.quaternion.angleTo(lastQuat) +
    camera.position.distanceTo(lastEye) / Math.max(1e-9, camera.position.distanceTo(controls.target));
  lastEye.copy(camera.position);
  lastQuat.copy(camera.quaternion);
  const now = performance.now();
  // By time, not frames: the camera must stay still (OrbitControls' damping has run out) for REST_MS.
  if (moved >= REST_EPSILON) lastMotion = now;
  if (now - lastMotion < REST_MS) return;
  const near = nearestView(controls.target, camera.position, poses);
  v.rests += 1;
  v.lastRest = { nearest: near.index, degrees: near.degrees, rotated };
  document.body.dataset.rests = String(v.rests);
  // Only a rotation ends in a snap: zooming or panning near a photo stays in 3D.
  const still = interactionStartPos && camera.position.distanceTo(interactionStartPos) <
    1e-4 * Math.max(1e-9, camera.position.distanceTo(controls.target));
  if (v.presentation && rotated && near.index >= 0 && near.degrees <= v.snapDegrees) startSnap(near.index);
  else if (v.presentation && still && resumeView >= 0) startSnap(resumeView, false);
  else setState('orbit');
}

// ---- loading ----
async function fetchViews() {
  try {
    const r = await fetch('views.json');
    return r.ok ? await r.json() : null;
  } catch (e) {
    console.warn('views.json: ' + e);
    return null;
  }
}

async function loadViews(j) {
  try {
    if (!j) return;
    v.views = Array.isArray(j.views) ? j.views : [];
    if (typeof j.snap_degrees === 'number') v.snapDegrees = j.snap_degrees;
    if (Array.isArray(j.up)) camera.up.fromArray(j.up).normalize();
    if (!params.get('ui') && (j.ui === 'minimal' || j.ui === 'full')) v.ui = j.ui;
    if (typeof j.start_view === 'string') v.startView = j.start_view;
  } catch (e) {
    console.warn('views.json: ' + e);
  }
  const q = parseFloat(params.get('snap'));
  if (q >= 0) v.snapDegrees = q;
  poses = v.views.map(viewPose);
}

function loadModel() {
  return new Promise((resolve, reject) => {
    new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).setDRACOLoader(dracoLoader(location.href)).load('model.glb', (gltf) => resolve(gltf.scene), undefined,
      (e) => reject(new Error('model.glb: ' + (e && e.message ? e.message : e))));
  });
}

function setupUi() {
  const mode = $('mode');
  // The panel offers only what the model has (look, issue 14): no map views, normal-map toggle,
  // "As photographed" light or presentation switch without the map or photos behind them.
  for (const opt of mode.options) {
    const need = { texture: 'map', occlusion: 'aoMap', normals: 'normalMap' }[opt.value];
    if (need && !v.maps[need]) { opt.disabled = true; opt.hidden = true; }
  }
  $('normalmap').closest('label').hidden = !v.maps.normalMap;
  $('presentation').closest('label').hidden = !v.views.length;
  for (const opt of $('lighting').options) if (opt.value === 'photo' && !v.maps.map && !v.photoTextured) opt.hidden = true;
  $('panel').hidden = v.ui === 'minimal';
  document.body.dataset.ui = v.ui;
  mode.addEventListener('change', () => { v.mode = mode.value; applyMaterials(); });
  $('wireframe').addEventListener('change', (e) => { v.wireframe = e.target.checked; applyMaterials(); });
  const nm = $('normalmap');
  nm.disabled = !v.maps.normalMap;
  nm.addEventListener('change', (e) => { v.normalMap = e.target.checked; applyMaterials(); });
  $('lighting').value = v.lighting;
  $('lighting').addEventListener('change', (e) => applyLighting(e.target.value));
  const pres = $('presentation');
  pres.checked = v.presentation;
  pres.disabled = !v.views.length;
  pres.addEventListener('change', (e) => {
    v.presentation = e.target.checked;
    if (!v.presentation) { leavePhoto(); setState('orbit'); }
  });
  $('reset').addEventListener('click', reset);
  window.addEventListener('keydown', (e) => { if (e.key === 'r' && (e.target === document.body || e.target === canvas)) reset(); });
  $('views-count').textContent = v.views.length ? `${v.views.length} photos` : '';
}

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  if (!controls) return;
  if (v.state === 'photo') setProjection(cameraProjectionFor(v.views[v.snappedView]));
  else if (v.state !== 'snapping') restoreOrbitProjection();
}

function frame(now) {
  requestAnimationFrame(frame);
  if (!controls) return;
  if (snap) stepSnap(now);
  else if (v.state !== 'photo') {
    controls.update();
    if (v.state === 'settling') checkRest();
  }
  renderer.render(scene, camera);
  v.frames = (v.frames || 0) + 1;
}

async function main(viewsJson) {
  setState('loading');
  resize();
  await loadViews(viewsJson);
  let root;
  try {
    root = await loadModel();
  } catch (e) {
    fail(e.message);
    return;
  }
  model = root;
  scene.add(model);
  model.traverse((o) => {
    if (!o.isMesh) return;
    if (!o.geometry.attributes.normal) smoothNormalsByPosition(o.geometry);
    const original = o.material;
    for (const k of ['map', 'aoMap', 'normalMap']) if (original[k]) v.maps[k] = true;
    if (original.isMeshBasicMaterial) v.photoTextured = true;  // KHR_materials_unlit
    meshes.push({ mesh: o, original, derived: {} });
  });
  // Photo-textured: the server serves the photos the texture came from, or the GLB says unlit.
  if (v.views.length && v.maps.map) v.photoTextured = true;
  new THREE.Box3().setFromObject(model).getBoundingSphere(sphere);
  if (!(sphere.radius > 0)) sphere.radius = 1;

  controls = new OrbitControls(camera, canvas);  // reads camera.up (set from views.json)
  controls.enableDamping = true;
  controls.dampingFactor = 0.12;
  controls.screenSpacePanning = true;
  controls.addEventListener('start', () => {
    const wasPhoto = v.state === 'photo' || v.state === 'snapping';
    resumeView = v.state === 'photo' ? v.snappedView : -1;
    leavePhoto();
    if (wasPhoto) controls.update();
    rotated = false;
    interactionStartEye = camera.position.clone().sub(controls.target).normalize();
    interactionStartPos = camera.position.clone();
    setState('orbit');
  });
  controls.addEventListener('change', () => {
    if (!interactionStartEye) return;
    const eye = camera.position.clone().sub(controls.target).normalize();
    if (eye.angleTo(interactionStartEye) > 1e-3) rotated = true;
  });
  controls.addEventListener('end', () => {
    lastMotion = performance.now();
    lastEye.copy(camera.position);
    lastQuat.copy(camera.quaternion);
    setState('settling');
  });

  home = homeView();
  applyLighting(params.get('lighting') || (v.photoTextured ? 'photo' : 'studio'));
  applyMaterials();
  setupUi();
  await matchPhotoBackground();
  goHome();
  const start = parseStartView(params.get('view') || v.startView, v.views);
  const startPhoto = start && start.photo >= 0 ? start.photo : start ? -1 : 0;
  if (v.presentation && v.views.length && params.get('start') !== '3d' && startPhoto >= 0) startSnap(startPhoto, false);
  v.ready = true;
  document.body.dataset.ready = '1';
  window.addEventListener('resize', resize);
  requestAnimationFrame(frame);
}

// Live view of the state for tests and scripts.
window.__viewer = {
  get state() { return v.state; },
  get snappedView() { return v.snappedView; },
  get mode() { return v.mode; },
  get wireframe() { return v.wireframe; },
  get normalMap() { return v.normalMap; },
  get lighting() { return v.lighting; },
  get presentation() { return v.presentation; },
  get ready() { return v.ready; },
  get views() { return v.views; },
  get snapDegrees() { return v.snapDegrees; },
  get rests() { return v.rests; },
  get lastRest() { return v.lastRest; },
  get maps() { return { ...v.maps }; },
  get frames() { return v.frames || 0; },
  get error() { return v.error; },
  get photoTextured() { return v.photoTextured; },
  get flatShaded() { return meshes.some((e) => e.mesh.material.flatShading); },
  get ui() { return v.ui; },
  get background() { return v.background.slice(); },
  get camera() { return { position: camera.position.toArray(), target: controls ? controls.target.toArray() : null }; },
  get photoOpacity() { return parseFloat(getComputedStyle(photoEl).opacity); },
  viewAngles,
  // Degrees around the orbit up axis (for tests that drag to a chosen viewpoint).
  azimuthOf(position) {
    const up = camera.up.clone().normalize();
    const d = new THREE.Vector3().fromArray(position).sub(controls.target).projectOnPlane(up).normalize();
    const ref = poses.length ? poses[0].position.clone().sub(controls.target).projectOnPlane(up).normalize()
      : new THREE.Vector3(0, 0, 1).projectOnPlane(up).normalize();
    const side = new THREE.Vector3().crossVectors(up, ref);
    return THREE.MathUtils.radToDeg(Math.atan2(d.dot(side), d.dot(ref)));
  },
  get azimuth() { return this.azimuthOf(camera.position.toArray()); },
  // Moves straight onto photographed view i (scripts, thumbnails); false when there is none.
  snapTo(i) {
    if (!(i >= 0 && i < v.views.length)) return false;
    leavePhoto();
    startSnap(i, false);
    return true;
  },
  // Hides the photo without leaving the photographed camera (checks that model and photo line up).
  peekModel(on) { photoEl.style.visibility = on ? 'hidden' : ''; },
};

// From file:// browsers do not let the page read model.glb and views.json beside it: say so.
if (location.protocol === 'file:') {
  fail('This page was opened from a file (file://), where browsers do not let it read model.glb beside it. ' +
    'Serve the folder with any web server (e.g. python3 -m http.server in it), or export with ' +
    'texforge view MODEL --export DIR --embed, which opens from file:// too.');
} else fetchViews().then((j) => (j && j.mode === 'map' ? startMap(j) : main(j)))
  .catch((e) => fail(String(e && e.stack ? e.stack : e)));

// texforge map: the mapping mode of the page (served by `texforge map`, see src/apps/map.cpp for
// the API). Mesh on the left, photo on the right; the user clicks corresponding points on both
// (a mesh click is a ray pick snapped to the nearest corner of the hit triangle: a vertex id), and
// Map asks the server to fit a parallel or perspective camera and texture the mesh from the photo.
//
// State for tests and scripts: window.__map (live getters, helpers that give the client position
// of a vertex or a photo pixel) and data-* attributes on <body> (mesh, photo, mapped, message).
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const $ = (id) => document.getElementById(id);
const MESH_TYPES = ['wrl', 'vrml', 'obj', 'ply', 'glb', 'off', 'stl'];
const PHOTO_TYPES = ['bmp', 'png', 'jpg', 'jpeg'];
const MIN_POINTS = { parallel: 3, perspective: 6, auto: 3 };
const CLICK_PX = 5;  // a press that moves less than this is a click (more: an orbit drag)

const m = {
  mesh: null,        // { name, vertices, triangles, version }
  photo: null,       // { name, width, height, version }
  pairs: [],         // { vertex: id | null, pixel: [x, y] | null, error: px | null }
  selected: -1,
  projection: 'parallel',
  mapped: null,      // the last Map's answer
  message: '', error: false, busy: false, output: null,
};

let renderer, scene, camera, controls, pivot, holder, rawMesh = null, texturedRoot = null, positions = null;
let sphere = new THREE.Sphere(new THREE.Vector3(), 1);
const raycaster = new THREE.Raycaster();

const extension = (name) => { const i = name.lastIndexOf('.'); return i < 0 ? '' : name.slice(i + 1).toLowerCase(); };

function say(text, error = false) {
  m.message = text;
  m.error = error;
  const el = $('map-message');
  el.textContent = text;
  el.classList.toggle('error', error);
  document.body.dataset.message = text;
  document.body.dataset.messageKind = error ? 'error' : 'info';
  if (error) console.warn('texforge map: ' + text);
}

async function api(path, options = {}) {
  const r = await fetch('api/' + path, options);
  const type = r.headers.get('content-type') || '';
  if (type.startsWith('application/json')) {
    const j = await r.json();
    if (!r.ok || j.error) throw new Error(j.error || `HTTP ${r.status}`);
    return j;
  }
  if (!r.ok) throw new Error(`${path}: HTTP ${r.status} ${(await r.text()).trim()}`);
  return r;
}

// ---- the mesh view ----
function setupScene() {
  const canvas = $('mesh-view');
  renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.outputColorSpace = THREE.SRGBColorSpace;
  scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe8e8e8);
  camera = new THREE.PerspectiveCamera(30, 1, 0.01, 100);
  scene.add(camera);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 1.8));
  const key = new THREE.DirectionalLight(0xffffff, 1.2);
  key.position.set(0.5, 0.8, 1);
  camera.add(key);
  pivot = new THREE.Group();     // at the model's centre: the rotate buttons turn it about there
  holder = new THREE.Group();    // the model, offset so that its centre is at the pivot
  pivot.add(holder);
  scene.add(pivot);
  controls = new OrbitControls(camera, canvas);
  controls.enableDamping = false;
  controls.screenSpacePanning = true;
  let dragging = false;
  controls.addEventListener('start', () => { dragging = true; });
  controls.addEventListener('end', () => { dragging = false; });
  controls.addEventListener('change', () => { if (dragging) framed = false; placeMarkers(); });
  let down = null;
  canvas.addEventListener('pointerdown', (e) => { down = { x: e.clientX, y: e.clientY }; });
  canvas.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down.x, e.clientY - down.y) < CLICK_PX) pickMesh(e.clientX, e.clientY);
    down = null;
  });
  window.addEventListener('resize', resize);
  new ResizeObserver(resize).observe(canvas);
  resize();
  requestAnimationFrame(frame);
}

function resize() {
  const canvas = $('mesh-view');
  renderer.setSize(canvas.clientWidth, canvas.clientHeight, false);
  camera.aspect = canvas.clientWidth / Math.max(1, canvas.clientHeight);
  camera.updateProjectionMatrix();
  if (framed && rawMesh) frontView();  // the model stays framed until the user moves it
  fitPhoto();
  placeMarkers();
}

let frames = 0;
function frame() {
  requestAnimationFrame(frame);
  renderer.render(scene, camera);
  frames++;
}

let framed = false;  // the view is frontView()'s, not moved since
function frontView() {
  framed = true;
  pivot.quaternion.identity();
  pivot.position.copy(sphere.center);
  holder.position.copy(sphere.center).negate();
  const half = THREE.MathUtils.degToRad(camera.fov / 2);
  const halfMin = Math.min(half, Math.atan(Math.tan(half) * camera.aspect));
  const distance = (sphere.radius / Math.sin(halfMin)) * 1.05;
  camera.position.copy(sphere.center).add(new THREE.Vector3(0, 0, distance));  // glTF / VRML front: +Z
  camera.near = distance / 100;
  camera.far = distance * 10;
  camera.updateProjectionMatrix();
  controls.target.copy(sphere.center);
  controls.update();
  placeMarkers();
}

function showMesh(info, buffer) {
  const nv = info.vertices, nt = info.triangles;
  positions = new Float32Array(buffer, 0, nv * 3);
  const index = new Uint32Array(buffer, nv * 12, nt * 3);
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  g.setIndex(new THREE.BufferAttribute(index, 1));
  const material = new THREE.MeshStandardMaterial({ color: 0xbdbdbd, roughness: 0.7, metalness: 0, side: THREE.DoubleSide });
  if (info.colors && buffer.byteLength >= nv * 12 + nt * 12 + nv * 16) {
    const rgba = new Float32Array(buffer, nv * 12 + nt * 12, nv * 4);
    g.setAttribute('color', new THREE.BufferAttribute(rgba, 4));
    material.vertexColors = true;
    material.color.set(0xffffff);
  }
  g.computeVertexNormals();
  g.computeBoundingSphere();
  if (rawMesh) { holder.remove(rawMesh); rawMesh.geometry.dispose(); }
  dropTextured();
  rawMesh = new THREE.Mesh(g, material);
  holder.add(rawMesh);
  sphere = g.boundingSphere.clone();
  if (!(sphere.radius > 0)) sphere.radius = 1;
  frontView();
}

function dropTextured() {
  if (texturedRoot) holder.remove(texturedRoot);
  texturedRoot = null;
  $('show-texture').disabled = true;
  if (rawMesh) rawMesh.visible = true;
}

async function showTextured(url) {
  const r = await api(url.replace(/^api\//, ''));
  const gltf = await new GLTFLoader().parseAsync(await r.arrayBuffer(), '');
  dropTextured();
  texturedRoot = gltf.scene;
  texturedRoot.traverse((o) => {
    if (o.isMesh && o.material) {
      // The photo's colours as they are (the photo already has its lighting).
      const map = o.material.map;
      o.material = new THREE.MeshBasicMaterial({ map, side: THREE.DoubleSide });
    }
  });
  holder.add(texturedRoot);
  const show = $('show-texture');
  show.disabled = false;
  applyTextureToggle();
}

function applyTextureToggle() {
  const on = $('show-texture').checked && texturedRoot;
  if (texturedRoot) texturedRoot.visible = !!on;
  if (rawMesh) rawMesh.visible = !on;
}

// A pick: the ray's first hit on the mesh, snapped to the nearest corner of the hit triangle.
function vertexAt(clientX, clientY) {
  if (!rawMesh) return null;
  const rect = $('mesh-view').getBoundingClientRect();
  const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObject(rawMesh, false)[0];
  if (!hit || !hit.face) return null;
  const local = rawMesh.worldToLocal(hit.point.clone());
  let best = -1, bestD = Infinity;
  for (const id of [hit.face.a, hit.face.b, hit.face.c]) {
    const d = local.distanceToSquared(new THREE.Vector3(positions[id * 3], positions[id * 3 + 1], positions[id * 3 + 2]));
    if (d < bestD) { bestD = d; best = id; }
  }
  return best;
}

function pickMesh(clientX, clientY) {
  if (!rawMesh) return;
  const id = vertexAt(clientX, clientY);
  if (id === null) { say('no surface under the click'); return; }
  let i = m.selected >= 0 && m.pairs[m.selected] && m.pairs[m.selected].vertex === null ? m.selected
    : m.pairs.findIndex((p) => p.vertex === null);
  if (i < 0) { m.pairs.push({ vertex: null, pixel: null, error: null }); i = m.pairs.length - 1; }
  m.pairs[i].vertex = id;
  m.selected = i;
  changed();
  say(`point ${i + 1}: vertex ${id}` + (m.pairs[i].pixel ? '' : ' - now click it on the photo'));
}

function vertexWorld(id) {
  return rawMesh.localToWorld(new THREE.Vector3(positions[id * 3], positions[id * 3 + 1], positions[id * 3 + 2]));
}

// Client (page) coordinates of vertex `id` in the mesh view.
function vertexClient(id) {
  const rect = $('mesh-view').getBoundingClientRect();
  const p = vertexWorld(id).project(camera);
  return { x: rect.left + ((p.x + 1) / 2) * rect.width, y: rect.top + ((1 - p.y) / 2) * rect.height, inFront: p.z < 1 };
}

// ---- the photo ----
// The photo fitted whole into its pane, times photoZoom (wheel), moved by photoPan (drag), in CSS px.
let photoZoom = 1, photoPan = [0, 0];
function fitPhoto() {
  const wrap = $('photo-wrap'), pane = $('photo-pane');
  if (!m.photo) return;
  const pw = pane.clientWidth - 12, ph = pane.clientHeight - 12;
  const s = Math.min(pw / m.photo.width, ph / m.photo.height) * photoZoom;
  const w = m.photo.width * s, h = m.photo.height * s;
  wrap.style.width = w + 'px';
  wrap.style.height = h + 'px';
  wrap.style.left = (pane.clientWidth - w) / 2 + photoPan[0] + 'px';
  wrap.style.top = (pane.clientHeight - h) / 2 + photoPan[1] + 'px';
}

// Wheel over the photo: zoom about the cursor (the pixel under it stays there), 1x to 32x.
function zoomPhoto(e) {
  if (!m.photo) return;
  e.preventDefault();
  const at = pixelFromClient(e.clientX, e.clientY);
  photoZoom = Math.min(32, Math.max(1, photoZoom * (e.deltaY < 0 ? 1.25 : 0.8)));
  if (photoZoom === 1) photoPan = [0, 0];
  fitPhoto();
  if (photoZoom > 1) {
    const q = pixelClient(at[0], at[1]);
    photoPan = [photoPan[0] + e.clientX - q.x, photoPan[1] + e.clientY - q.y];
    fitPhoto();
  }
  placeMarkers();
  document.body.dataset.photoZoom = String(photoZoom);
}

// Photo pixel (texforge's convention: the top-left pixel's centre is (0.5, 0.5)) <-> client.
function pixelFromClient(clientX, clientY) {
  const r = $('photo-img').getBoundingClientRect();
  return [((clientX - r.left) / r.width) * m.photo.width, ((clientY - r.top) / r.height) * m.photo.height];
}
function pixelClient(x, y) {
  const r = $('photo-img').getBoundingClientRect();
  return { x: r.left + (x / m.photo.width) * r.width, y: r.top + (y / m.photo.height) * r.height };
}

function clampPixel(p) {
  return [Math.min(Math.max(p[0], 0), m.photo.width), Math.min(Math.max(p[1], 0), m.photo.height)];
}

function pickPhoto(clientX, clientY) {
  const px = clampPixel(pixelFromClient(clientX, clientY));
  let i = m.selected >= 0 && m.pairs[m.selected] && m.pairs[m.selected].pixel === null ? m.selected
    : m.pairs.findIndex((p) => p.pixel === null);
  if (i < 0) { m.pairs.push({ vertex: null, pixel: null, error: null }); i = m.pairs.length - 1; }
  m.pairs[i].pixel = px;
  m.selected = i;
  changed();
  say(`point ${i + 1}: pixel ${px[0].toFixed(1)}, ${px[1].toFixed(1)}` + (m.pairs[i].vertex === null ? ' - now click it on the mesh' : ''));
}

// ---- markers (numbered, draggable) ----
// A drag lives here, not on its marker element: placeMarkers() rebuilds the markers whenever the
// layout or the view changes (a resize, a status line, the texture arriving), and a drag must
// survive that.
let drag = null;  // { pair, side: 'mesh' | 'photo', pointer }

function marker(container, i, side) {
  const el = document.createElement('div');
  el.className = 'mk' + (i === m.selected ? ' sel' : '');
  el.textContent = String(i + 1);
  el.dataset.pair = String(i);
  el.addEventListener('pointerdown', (e) => {
    e.preventDefault();
    e.stopPropagation();
    m.selected = i;
    drag = { pair: i, side, pointer: e.pointerId };
  });
  container.appendChild(el);
  return el;
}

function dragTo(clientX, clientY) {
  const p = m.pairs[drag.pair];
  if (!p) return;
  if (drag.side === 'mesh') {
    const id = vertexAt(clientX, clientY);
    if (id === null) return;
    p.vertex = id;
  } else {
    p.pixel = clampPixel(pixelFromClient(clientX, clientY));
  }
  p.error = null;
  placeMarkers();
}

function setupDrag() {
  window.addEventListener('pointermove', (e) => {
    if (drag && e.pointerId === drag.pointer) dragTo(e.clientX, e.clientY);
  });
  const end = (e) => {
    if (!drag || e.pointerId !== drag.pointer) return;
    drag = null;
    changed();
  };
  window.addEventListener('pointerup', end);
  window.addEventListener('pointercancel', end);
}

function placeMarkers() {
  const meshMarks = $('mesh-marks'), photoMarks = $('photo-marks');
  meshMarks.replaceChildren();
  photoMarks.replaceChildren();
  const paneRect = $('mesh-pane').getBoundingClientRect();
  const wr = $('photo-wrap').getBoundingClientRect();
  m.pairs.forEach((p, i) => {
    if (p.vertex !== null && rawMesh) {
      const c = vertexClient(p.vertex);
      const el = marker(meshMarks, i, 'mesh');
      el.style.left = c.x - paneRect.left + 'px';
      el.style.top = c.y - paneRect.top + 'px';
      el.hidden = !c.inFront;
    }
    if (p.pixel && m.photo) {
      const c = pixelClient(p.pixel[0], p.pixel[1]);
      const el = marker(photoMarks, i, 'photo');
      el.style.left = c.x - wr.left + 'px';
      el.style.top = c.y - wr.top + 'px';
    }
  });
}

// ---- the pair list and the Map button ----
const complete = () => m.pairs.filter((p) => p.vertex !== null && p.pixel);

function mapBlocker() {
  if (!m.mesh) return 'open a mesh';
  if (!m.photo) return 'open a photo';
  const n = complete().length, need = MIN_POINTS[m.projection];
  if (m.pairs.some((p) => p.vertex === null || !p.pixel)) return 'finish the open pair (a point on both sides)';
  if (n < need) return `${m.projection} needs ${need} pairs (${n} so far)`;
  if (m.busy) return 'mapping...';
  return '';
}

function changed() {
  const body = $('pairs').tBodies[0];
  body.replaceChildren();
  m.pairs.forEach((p, i) => {
    const tr = document.createElement('tr');
    if (i === m.selected) tr.className = 'sel';
    const cells = [String(i + 1), p.vertex === null ? '-' : String(p.vertex),
      p.pixel ? `${p.pixel[0].toFixed(1)}, ${p.pixel[1].toFixed(1)}` : '-', p.error === null ? '' : `${p.error.toFixed(2)} px`];
    for (const c of cells) { const td = document.createElement('td'); td.textContent = c; tr.appendChild(td); }
    tr.addEventListener('click', () => { m.selected = i; changed(); });
    body.appendChild(tr);
  });
  const reason = mapBlocker();
  $('map-run').disabled = reason !== '';
  $('map-reason').textContent = reason;
  $('map-reason').title = reason;
  $('pair-delete').disabled = !(m.selected >= 0 && m.selected < m.pairs.length);
  document.body.dataset.pairs = String(complete().length);
  document.body.dataset.mapReady = reason === '' ? '1' : '0';
  placeMarkers();
}

function deleteSelected() {
  if (!(m.selected >= 0 && m.selected < m.pairs.length)) return;
  m.pairs.splice(m.selected, 1);
  m.selected = Math.min(m.selected, m.pairs.length - 1);
  changed();
  say('pair deleted');
}

// ---- loading files ----
async function uploadMesh(file) {
  say(`loading ${file.name}...`);
  try {
    const info = await api('mesh?name=' + encodeURIComponent(file.name), { method: 'POST', body: await file.arrayBuffer() });
    await loadMeshFromServer(info);
    m.pairs.forEach((p) => { p.vertex = null; p.error = null; });
    m.pairs = m.pairs.filter((p) => p.pixel);
    changed();
    say(`${info.name}: ${info.vertices} vertices, ${info.triangles} triangles` + (info.warnings && info.warnings.length ? ' (' + info.warnings.join('; ') + ')' : ''));
  } catch (e) {
    say(e.message, true);
  }
}

async function loadMeshFromServer(info) {
  const r = await api('mesh.bin?v=' + info.version);
  showMesh(info, await r.arrayBuffer());
  m.mesh = info;
  m.mapped = null;
  $('mesh-hint').hidden = true;
  document.body.dataset.mesh = info.name;
  document.body.dataset.mapped = '0';
  resetResult();
}

async function uploadPhoto(file) {
  say(`loading ${file.name}...`);
  try {
    const info = await api('photo?name=' + encodeURIComponent(file.name), { method: 'POST', body: await file.arrayBuffer() });
    await loadPhotoFromServer(info);
    m.pairs.forEach((p) => { p.pixel = null; p.error = null; });
    m.pairs = m.pairs.filter((p) => p.vertex !== null);
    changed();
    say(`${info.name}: ${info.width} x ${info.height} pixels`);
  } catch (e) {
    say(e.message, true);
  }
}

async function loadPhotoFromServer(info) {
  const img = $('photo-img');
  img.src = 'api/photo.png?v=' + info.version;
  await img.decode();
  m.photo = info;
  m.mapped = null;
  photoZoom = 1;
  photoPan = [0, 0];
  $('photo-wrap').hidden = false;
  $('photo-hint').hidden = true;
  document.body.dataset.photo = info.name;
  document.body.dataset.mapped = '0';
  fitPhoto();
  resetResult();
}

function resetResult() {
  dropTextured();
  $('map-save').disabled = true;
  $('map-download').classList.add('off');
  $('landmarks-download').classList.add('off');
  $('map-result').textContent = '';
}

// One file from an input or a drop: by its type to the mesh or the photo (the server checks again).
function openFile(file, want) {
  if (!file) { say(`no ${want || 'file'} chosen (empty path)`, true); return; }
  const ext = extension(file.name);
  const kind = want || (MESH_TYPES.includes(ext) ? 'mesh' : PHOTO_TYPES.includes(ext) ? 'photo' : '');
  if (!kind) {
    say(`${file.name}: not a mesh (.wrl .obj .ply .glb) or photo (.bmp .png .jpg) file`, true);
    return;
  }
  if (kind === 'mesh') uploadMesh(file);
  else uploadPhoto(file);
}

function setupDrop(pane) {
  pane.addEventListener('dragover', (e) => { e.preventDefault(); pane.classList.add('dragover'); });
  pane.addEventListener('dragleave', () => pane.classList.remove('dragover'));
  pane.addEventListener('drop', (e) => {
    e.preventDefault();
    pane.classList.remove('dragover');
    const files = e.dataTransfer ? e.dataTransfer.files : null;
    if (!files || !files.length) { say('nothing was dropped (drop a file)', true); return; }
    const ext = extension(files[0].name);
    // A photo dropped on the mesh side (or a mesh on the photo side) still goes where it belongs.
    openFile(files[0], MESH_TYPES.includes(ext) ? 'mesh' : PHOTO_TYPES.includes(ext) ? 'photo' : '');
  });
}

// ---- Map and Save ----
async function runMap() {
  if (mapBlocker()) return;
  m.busy = true;
  changed();
  say('mapping...');
  const landmarks = complete().map((p) => ({ vertex: p.vertex, pixel: p.pixel }));
  try {
    const j = await api('map', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ landmarks, projection: m.projection, pixel_centers: 'half' }) });
    m.mapped = j;
    complete().forEach((p, i) => { p.error = j.residual_px[i]; });
    await showTextured(j.result);
    $('map-save').disabled = !m.output;
    $('map-save').title = m.output ? `write ${m.output}` : 'start texforge map with -o OUT.glb to save here (or use Download)';
    const dl = $('map-download');
    dl.href = j.result;
    dl.classList.remove('off');
    const ll = $('landmarks-download');
    ll.href = 'api/landmarks.json?v=' + j.version;
    ll.classList.remove('off');
    const loo = j.loo_rms_px === null ? 'leave-one-out: needs more points than the fit has unknowns' : `leave-one-out RMS ${j.loo_rms_px.toFixed(2)} px`;
    $('map-result').textContent = `${j.camera} camera\nRMS ${j.rms_px.toFixed(2)} px\n${loo}\nfacing ${j.facing.toFixed(2)}\n` +
      `${j.faces_unseen} of ${j.faces} faces unseen` + (j.warnings.length ? '\n' + j.warnings.join('\n') : '');
    document.body.dataset.mapped = String(j.version);
    say(`mapped: ${j.camera} camera, RMS ${j.rms_px.toFixed(2)} px` + (j.warnings.length ? ' (see the notes on the right)' : ''));
  } catch (e) {
    say(e.message, true);
  } finally {
    m.busy = false;
    changed();
  }
}

async function runSave() {
  try {
    const j = await api('save', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{}' });
    document.body.dataset.saved = j.written.join(' ');
    say(`wrote ${j.written.join(', ')}; on the command line: ${j.command}`);
  } catch (e) {
    say(e.message, true);
  }
}

// ---- move / rotate / zoom buttons (the paper's), besides mouse and touch (OrbitControls) ----
function nav(kind, axis, sign) {
  const step = sphere.radius * 0.1;
  if (kind === 'reset') { frontView(); return; }
  framed = false;
  if (kind === 'zoom') {
    const d = camera.position.clone().sub(controls.target);
    d.multiplyScalar(sign > 0 ? 1 / 1.25 : 1.25);
    camera.position.copy(controls.target).add(d);
  } else if (kind === 'move') {
    // Along the screen's axes: the model moves, seen from where the camera is.
    const dir = new THREE.Vector3(axis === 'x' ? 1 : 0, axis === 'y' ? 1 : 0, 0).applyQuaternion(camera.quaternion);
    pivot.position.addScaledVector(dir, sign * step);
  } else if (kind === 'rotate') {
    const a = new THREE.Vector3(axis === 'x' ? 1 : 0, axis === 'y' ? 1 : 0, axis === 'z' ? 1 : 0);
    pivot.rotateOnWorldAxis(a, sign * THREE.MathUtils.degToRad(15));
  }
  pivot.updateMatrixWorld(true);
  controls.update();
  placeMarkers();
}

function setupUi(start) {
  for (const id of ['stage', 'panel', 'status']) $(id).style.display = 'none';
  $('map').hidden = false;
  document.title = 'texforge map';
  $('mesh-file').addEventListener('change', (e) => { openFile(e.target.files[0], 'mesh'); e.target.value = ''; });
  $('photo-file').addEventListener('change', (e) => { openFile(e.target.files[0], 'photo'); e.target.value = ''; });
  setupDrop($('mesh-pane'));
  setupDrop($('photo-pane'));
  const proj = $('projection');
  proj.value = ['parallel', 'perspective', 'auto'].includes(start.projection) ? start.projection : 'parallel';
  m.projection = proj.value;
  proj.addEventListener('change', () => { m.projection = proj.value; changed(); });
  $('map-run').addEventListener('click', runMap);
  $('map-save').addEventListener('click', runSave);
  $('pair-delete').addEventListener('click', deleteSelected);
  setupDrag();
  $('show-texture').addEventListener('change', applyTextureToggle);
  for (const b of document.querySelectorAll('#nav button')) {
    b.addEventListener('click', () => nav(b.dataset.nav, b.dataset.axis, Number(b.dataset.sign)));
  }
  window.addEventListener('keydown', (e) => {
    if ((e.key === 'Delete' || e.key === 'Backspace') && e.target.tagName !== 'INPUT' && e.target.tagName !== 'SELECT') deleteSelected();
  });
  // On the photo: a click picks a pixel, a drag pans (when zoomed in), the wheel zooms.
  const wrap = $('photo-wrap');
  let down = null;
  wrap.addEventListener('pointerdown', (e) => {
    if (e.target.id !== 'photo-img') return;
    down = { x: e.clientX, y: e.clientY, pan: photoPan.slice(), panning: false };
    wrap.setPointerCapture(e.pointerId);
  });
  wrap.addEventListener('pointermove', (e) => {
    if (!down) return;
    const dx = e.clientX - down.x, dy = e.clientY - down.y;
    if (!down.panning && Math.hypot(dx, dy) < CLICK_PX) return;
    down.panning = true;
    if (photoZoom > 1) {
      photoPan = [down.pan[0] + dx, down.pan[1] + dy];
      fitPhoto();
      placeMarkers();
    }
  });
  wrap.addEventListener('pointerup', (e) => {
    if (down && !down.panning) pickPhoto(e.clientX, e.clientY);
    down = null;
  });
  wrap.addEventListener('pointercancel', () => { down = null; });
  $('photo-pane').addEventListener('wheel', zoomPhoto, { passive: false });
}

export async function startMap() {
  const start = await api('state');
  m.output = start.output;
  setupUi(start);  // shows the mapping layout first, so that the canvas has its size
  setupScene();
  try {
    if (start.mesh) await loadMeshFromServer(start.mesh);
    if (start.photo) await loadPhotoFromServer(start.photo);
    for (const l of start.landmarks || []) m.pairs.push({ vertex: l.vertex, pixel: l.pixel, error: null });
  } catch (e) {
    say(e.message, true);
  }
  changed();
  if (!m.message) say(start.mesh && start.photo ? 'click a point on the mesh, then the same point on the photo'
    : 'open a mesh and a photo (buttons above, or drop the files)');
  document.body.dataset.state = 'map';
  document.body.dataset.ready = '1';
}

window.__map = {
  get pairs() { return m.pairs.map((p) => ({ ...p })); },
  get mesh() { return m.mesh; },
  get photo() { return m.photo; },
  get mapped() { return m.mapped; },
  get message() { return m.message; },
  get error() { return m.error; },
  get selected() { return m.selected; },
  get frames() { return frames; },
  get textured() { return !!(texturedRoot && texturedRoot.visible); },
  vertexClient,
  pixelClient,
  vertexPosition(id) { return [positions[id * 3], positions[id * 3 + 1], positions[id * 3 + 2]]; },
  get view() { return { camera: camera.position.toArray(), target: controls.target.toArray(), pivot: pivot.position.toArray(), quat: pivot.quaternion.toArray(), zoom: camera.zoom, aspect: camera.aspect, canvas: [renderer.domElement.width, renderer.domElement.height] }; },
  meshRect() { const r = $('mesh-view').getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; },
};

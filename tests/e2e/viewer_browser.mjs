// Browser test of `texforge view` in real headless Chromium (playwright-core + Debian's chromium).
//   node viewer_browser.mjs TEXFORGE MODEL.glb PHOTOS_DIR OUT_DIR [BAKED.glb [WEATHERED.glb]]
// PHOTOS_DIR holds cameras.json + images/ (+ masks/ when the photos are renderings of the model);
// BAKED.glb has normal + occlusion + base-colour maps (the map toggles are checked on it);
// WEATHERED.glb (texforge weather apply: base colour + normal map): its normal map changes the
// textured picture.
// Checks: no console errors; the model is drawn (object pixels vs background); a drag rotates it;
// toggles change the picture; the page starts on photo 0; a rest far from photos stays 3D; a rest
// near a photographed view shows that photo (state, element, screenshot pixels = the photo); with
// masks, the snapped 3D view lines up with the photo (silhouette IoU, colour); the map toggles of a
// baked model; --export's folder works from a plain static web server.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { startView, stopView, stopAllViews } from './lib/view_server.mjs';
import { decodePNG, rgbAt } from './png.mjs';

const [texforge, model, photos, out, baked, weathered] = process.argv.slice(2);
const W = 800, H = 600;
// The 3D view's background: the viewer's grey, or the photos' backdrop colour in presentation mode
// (one background for photos and 3D); openPage reads it from the page.
let BG = [232, 232, 232];
let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
};

const startServer = (args, glb = model) => startView(texforge, [glb, ...args]);
const stopServer = stopView;

const shot = async (page, name) => {
  await measureUi(page);
  const buf = await page.screenshot();
  fs.writeFileSync(path.join(out, name + '.png'), buf);
  return decodePNG(buf);
};
let ui = [];  // [left, top, right, bottom] of the page's panels (device pixels = CSS pixels here)
const inUi = (x, y) => ui.some((r) => x >= r[0] - 2 && x <= r[2] + 2 && y >= r[1] - 2 && y <= r[3] + 2);
async function measureUi(page) {
  ui = ui.concat(await page.evaluate(() => ['panel', 'status'].map((id) => document.getElementById(id).getBoundingClientRect())
    .filter((r) => r.width > 0).map((r) => [r.left, r.top, r.right, r.bottom])));
}
const isBg = (c) => Math.abs(c[0] - BG[0]) + Math.abs(c[1] - BG[1]) + Math.abs(c[2] - BG[2]) <= 12;
function objectFraction(img) {
  let n = 0;
  let total = 0;
  for (let y = 0; y < img.height; y += 2)
    for (let x = 0; x < img.width; x += 2) {
      if (inUi(x, y)) continue;
      if (!isBg(rgbAt(img, x, y))) n++;
      total++;
    }
  return n / total;
}
// Fraction of pixels (in the area away from the UI panel) that differ by more than 24 in sum.
function changedFraction(a, b) {
  let n = 0, total = 0;
  for (let y = 0; y < a.height; y += 2)
    for (let x = 0; x < a.width; x += 2) {
      if (inUi(x, y)) continue;
      const p = rgbAt(a, x, y), q = rgbAt(b, x, y);
      if (Math.abs(p[0] - q[0]) + Math.abs(p[1] - q[1]) + Math.abs(p[2] - q[2]) > 24) n++;
      total++;
    }
  return n / total;
}
// Where the photo sits in the screenshot (object-fit: contain), in device pixels.
function fit(img, photo) {
  const s = Math.min(img.width / photo.width, img.height / photo.height);
  return { s, x: (img.width - photo.width * s) / 2, y: (img.height - photo.height * s) / 2 };
}
// Mean absolute difference (0-255) between the screenshot and the photo, sampled inside the photo
// away from the UI panel and the photo's borders.
function photoDifference(img, photo) {
  const f = fit(img, photo);
  let sum = 0, n = 0;
  for (let py = 4; py < photo.height - 4; py += 3)
    for (let px = 4; px < photo.width - 4; px += 3) {
      const x = Math.round(f.x + (px + 0.5) * f.s - 0.5), y = Math.round(f.y + (py + 0.5) * f.s - 0.5);
      if (inUi(x, y)) continue;
      const a = rgbAt(img, x, y), b = rgbAt(photo, px, py);
      sum += (Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2])) / 3;
      n++;
    }
  return sum / n;
}
// Silhouette IoU between the 3D rendering (non-background pixels) and the photo's mask, and the
// mean colour difference inside both (the viewer's unlit texture mode vs texforge render's photo).
function alignment(img, photo, mask) {
  const f = fit(img, mask);
  let inter = 0, uni = 0, diff = 0;
  for (let py = 0; py < mask.height; py += 2)
    for (let px = 0; px < mask.width; px += 2) {
      const x = Math.round(f.x + (px + 0.5) * f.s - 0.5), y = Math.round(f.y + (py + 0.5) * f.s - 0.5);
      if (inUi(x, y)) continue;
      const c = rgbAt(img, x, y), a = !isBg(c), b = rgbAt(mask, px, py)[0] >= 128;
      if (a && b) {
        inter++;
        const p = rgbAt(photo, px, py);
        diff += (Math.abs(c[0] - p[0]) + Math.abs(c[1] - p[1]) + Math.abs(c[2] - p[2])) / 3;
      }
      if (a || b) uni++;
    }
  return { iou: uni ? inter / uni : 0, diff: inter ? diff / inter : 255 };
}
async function checkAlignment(page, k, photo, mask, name) {
  await page.selectOption('#mode', 'texture');
  await page.evaluate(() => window.__viewer.peekModel(true));
  await settle(page);
  const a = alignment(await shot(page, name), photo, mask);
  check(a.iou > 0.95, `the 3D model at photo ${k}'s camera lines up with the photo (silhouette IoU ${a.iou.toFixed(3)})`);
  check(a.diff < 8, `... and its unlit texture matches the photo inside the silhouette (mean difference ${a.diff.toFixed(1)} / 255)`);
  await page.evaluate(() => window.__viewer.peekModel(false));
  await page.selectOption('#mode', 'textured');
  await settle(page);
}

async function drag(page, dx, dy = 0, steps = 12) {
  const x0 = W / 2 + 60, y0 = H / 2;
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) await page.mouse.move(x0 + (dx * i) / steps, y0 + (dy * i) / steps);
  await page.mouse.up();
}
const viewer = (page, expr) => page.evaluate(`window.__viewer.${expr}`);
async function waitRest(page, before) {
  await page.waitForFunction((n) => window.__viewer.rests > n && window.__viewer.state !== 'settling', before, { timeout: 15000 });
}
async function settle(page) {  // a few frames so the canvas shows the current state
  const f = await viewer(page, 'frames');
  await page.waitForFunction((n) => window.__viewer.frames > n + 3, f);
}

async function checkToggles(page, before, toggles) {
  for (const [what, act, undo] of toggles) {
    await act();
    await settle(page);
    const img = await shot(page, 'toggle_' + what.replace(/\W+/g, '_'));
    const d = changedFraction(before, img);
    check(d > 0.005, `toggle ${what} changes the picture (${(100 * d).toFixed(1)}% of pixels)`);
    await undo();
    await settle(page);
  }
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
async function openPage(url) {
  ui = [];
  const page = await browser.newPage({ viewport: { width: W, height: H }, deviceScaleFactor: 1 });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  page.on('response', (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.goto(url);
  await page.waitForFunction(() => window.__viewer && (window.__viewer.ready || window.__viewer.state === 'error'), null, { timeout: 60000 });
  check(await viewer(page, 'state') !== 'error', `page loads (${await viewer(page, 'error') || 'no error'})`);
  BG = await viewer(page, 'background');
  await settle(page);
  return page;
}

try {
  // ---- 1. model only ----
  const s1 = await startServer([]);
  const page = await openPage(s1.url);
  const base = await shot(page, '1_loaded');
  const frac = objectFraction(base);
  check(frac > 0.03 && frac < 0.9, `model visible: ${(100 * frac).toFixed(1)}% of the canvas is object pixels`);
  check(await viewer(page, 'state') === 'orbit', 'state is orbit');

  const r0 = await viewer(page, 'rests');
  const az0 = await viewer(page, 'azimuth');
  await drag(page, 150);
  await waitRest(page, r0);
  const az1 = await viewer(page, 'azimuth');
  const rotated = await shot(page, '2_dragged');
  const ch = changedFraction(base, rotated);
  check(Math.abs(az1 - az0) > 10, `a drag rotates the view (azimuth ${az0.toFixed(1)} -> ${az1.toFixed(1)} deg)`);
  check(ch > 0.01, `a drag changes the picture (${(100 * ch).toFixed(1)}% of pixels)`);
  check(objectFraction(rotated) > 0.03, 'model still visible after the drag');

  await checkToggles(page, rotated, [
    ['wireframe', () => page.check('#wireframe'), () => page.uncheck('#wireframe')],
    ['untextured (shaded)', () => page.selectOption('#mode', 'shaded'), () => page.selectOption('#mode', 'textured')],
    ['texture only', () => page.selectOption('#mode', 'texture'), () => page.selectOption('#mode', 'textured')],
    ['lighting: dramatic', () => page.selectOption('#lighting', 'dramatic'), () => page.selectOption('#lighting', 'studio')],
  ]);
  const back = await shot(page, '3_toggled_back');
  check(changedFraction(rotated, back) < 0.002, 'toggling back restores the picture');
  await page.click('#reset');
  await settle(page);
  check(changedFraction(base, await shot(page, '4_reset')) < 0.002, 'reset returns to the first view');
  await page.close();
  const stop1 = await stopServer(s1);
  check(stop1.code === 0 && stop1.ms < 3000, `Ctrl-C stops the server (exit ${stop1.code}, ${stop1.ms} ms)`);

  // ---- 2. presentation mode ----
  const cams = JSON.parse(fs.readFileSync(path.join(photos, 'cameras.json'), 'utf8'));
  const s2 = await startServer(['--photos', path.join(photos, 'cameras.json')]);
  const p2 = await openPage(s2.url);
  const views = await viewer(p2, 'views');
  check(views.length === cams.images.length, `views.json has ${views.length} views`);
  const photoOf = (i) => {
    const img = cams.images[i];
    return decodePNG(fs.readFileSync(path.join(photos, img.image || 'images/' + img.name)));
  };
  const maskOf = (i) => {
    const p = path.join(photos, 'masks', path.basename(cams.images[i].image || cams.images[i].name).replace(/\.[^.]+$/, '.png'));
    return fs.existsSync(p) ? decodePNG(fs.readFileSync(p)) : null;
  };
  await p2.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.photoOpacity === 1, null, { timeout: 15000 });
  check(await viewer(p2, 'snappedView') === 0, 'starts on photo 0');
  const start = await shot(p2, '5_photo0');
  const d0 = photoDifference(start, photoOf(0));
  check(d0 < 2, `the screenshot shows photo 0 (mean difference ${d0.toFixed(2)} / 255)`);
  const mask0 = maskOf(0);
  if (mask0) await checkAlignment(p2, 0, photoOf(0), mask0, '5_photo0_model');
  else console.log('note: no masks (photos are stand-ins, not renderings): 3D/photo alignment not checked');

  // Half-way between two photos: the drag returns to 3D and a rest there stays 3D.
  const spacing = 360 / views.length;
  const azA = await viewer(p2, 'azimuth');
  let rests = await viewer(p2, 'rests');
  const pxPerDegGuess = H / 360;  // OrbitControls: a drag of the canvas height turns 360 deg
  await drag(p2, (spacing / 2) * pxPerDegGuess);
  check(await viewer(p2, 'snappedView') === -1, 'dragging leaves the photo');
  await waitRest(p2, rests);
  const azB = await viewer(p2, 'azimuth');
  const last = await viewer(p2, 'lastRest');
  check(await viewer(p2, 'state') === 'orbit', `a rest ${last.degrees.toFixed(1)} deg from the nearest photo stays 3D`);
  await p2.waitForFunction(() => window.__viewer.photoOpacity === 0);
  const mid = await shot(p2, '6_between');
  check(objectFraction(mid) > 0.03 && changedFraction(start, mid) > 0.05, 'the 3D model is shown between photos');

  // Drag on to land ~2 deg before the next photo: it snaps there and crossfades to its photo.
  const moved = ((azB - azA + 540) % 360) - 180;
  const pxPerDeg = ((spacing / 2) * pxPerDegGuess) / moved;  // measured (sign included)
  const remaining = spacing - Math.abs(moved) - 2;
  rests = await viewer(p2, 'rests');
  await drag(p2, remaining * Math.abs(pxPerDeg) * Math.sign(pxPerDeg) * Math.sign(moved));
  await waitRest(p2, rests);
  const rest2 = await viewer(p2, 'lastRest');
  await p2.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.photoOpacity === 1, null, { timeout: 15000 })
    .catch(() => {});
  const k = await viewer(p2, 'snappedView');
  check(await viewer(p2, 'state') === 'photo' && k === rest2.nearest && k !== 0,
    `a rest ${rest2.degrees.toFixed(1)} deg from photo ${rest2.nearest} snaps to it (snapped ${k})`);
  const onPhoto = await shot(p2, '7_photo_k');
  if (k >= 0) {
    const dk = photoDifference(onPhoto, photoOf(k));
    check(dk < 2, `the screenshot shows photo ${k} (mean difference ${dk.toFixed(2)} / 255)`);
    const dother = photoDifference(onPhoto, photoOf(0));
    check(dother > dk + 3, `... and not photo 0 (difference ${dother.toFixed(2)})`);
    const maskK = maskOf(k);
    if (maskK) await checkAlignment(p2, k, photoOf(k), maskK, '7_photo_k_model');
  }
  // A click without motion keeps the photo; a drag returns to 3D.
  rests = await viewer(p2, 'rests');
  await p2.mouse.click(W / 2 + 60, H / 2);
  await waitRest(p2, rests);
  await p2.waitForFunction(() => window.__viewer.state === 'photo', null, { timeout: 5000 }).catch(() => {});
  check(await viewer(p2, 'state') === 'photo', 'a click on the photo keeps it');
  await drag(p2, -40, 10);
  check(await viewer(p2, 'state') !== 'photo', 'dragging again returns to 3D');
  await p2.click('#reset');
  const resetOk = await p2.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.snappedView === 0 &&
    window.__viewer.photoOpacity === 1, null, { timeout: 15000 }).then(() => true, () => false);
  check(resetOk && photoDifference(await shot(p2, '7_reset'), photoOf(0)) < 2, 'Reset goes back to photo 0');
  await p2.evaluate(() => window.__viewer.snapTo(2));
  const snapOk = await p2.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.snappedView === 2 &&
    window.__viewer.photoOpacity === 1, null, { timeout: 15000 }).then(() => true, () => false);
  check(snapOk && photoDifference(await shot(p2, '7_snap2'), photoOf(2)) < 2, '__viewer.snapTo(2) shows photo 2');
  await p2.close();
  const stop2 = await stopServer(s2);
  check(stop2.code === 0, `server 2 stops cleanly (exit ${stop2.code})`);

  // ---- 3. a baked model: normal map on/off, occlusion and normal-map images ----
  if (baked) {
    const s3 = await startServer([], baked);
    const p3 = await openPage(s3.url);
    const maps = await viewer(p3, 'maps');
    check(maps.map && maps.aoMap && maps.normalMap, `baked model has base colour, occlusion and normal maps (${Object.keys(maps)})`);
    const b0 = await shot(p3, '8_baked');
    check(objectFraction(b0) > 0.03, 'baked model visible');
    check(await viewer(p3, 'lighting') === 'studio', 'a model without photos opens with the Studio light');
    // (look, issue 14) The baked normal map must show under the default light, textured.
    // Share of the object's pixels that change by more than 24 (sum of RGB) when it is switched off
    // (this bake's map holds fine detail only; 2.1% with the new Studio light).
    await p3.uncheck('#normalmap');
    await settle(p3);
    const b1 = await shot(p3, '8_baked_no_normal_map');
    await p3.check('#normalmap');
    await settle(p3);
    const nmShare = changedFraction(b0, b1) / objectFraction(b0);
    check(nmShare > 0.01, `the baked normal map shows under the default light, textured (${(100 * nmShare).toFixed(1)}% of the object's pixels change)`);
    // The normal map shows best on the untextured model under a single side light.
    await p3.selectOption('#mode', 'shaded');
    await p3.selectOption('#lighting', 'dramatic');
    await settle(p3);
    const withNormals = await shot(p3, '8_baked_shaded');
    await checkToggles(p3, withNormals, [['normal map off', () => p3.uncheck('#normalmap'), () => p3.check('#normalmap')]]);
    await p3.selectOption('#mode', 'textured');
    await p3.selectOption('#lighting', 'studio');
    await settle(p3);
    await checkToggles(p3, b0, [
      ['occlusion map', () => p3.selectOption('#mode', 'occlusion'), () => p3.selectOption('#mode', 'textured')],
      ['normal map image', () => p3.selectOption('#mode', 'normals'), () => p3.selectOption('#mode', 'textured')],
    ]);
    await p3.close();
    await stopServer(s3);
  }

  // ---- 3b. a weathered model: textured with its normal map, which changes the lit picture ----
  if (weathered) {
    const s5 = await startServer([], weathered);
    const p5 = await openPage(s5.url);
    const maps = await viewer(p5, 'maps');
    check(maps.map && maps.normalMap, `weathered model has base colour and normal maps (${Object.keys(maps)})`);
    await p5.selectOption('#lighting', 'dramatic');
    await settle(p5);
    const w0 = await shot(p5, '10_weathered');
    check(objectFraction(w0) > 0.03, 'weathered model visible');
    await checkToggles(p5, w0, [['weathered normal map off', () => p5.uncheck('#normalmap'), () => p5.check('#normalmap')]]);
    await p5.close();
    const stop5 = await stopServer(s5);
    check(stop5.code === 0, `weathered model's server stops cleanly (exit ${stop5.code})`);
  }

  // ---- 4. --export: the folder works from a plain static server (python3 -m http.server) ----
  const exp = path.join(out, 'export');
  fs.rmSync(exp, { recursive: true, force: true });
  const ex = spawn(texforge, ['view', model, '--photos', path.join(photos, 'cameras.json'), '--export', exp, '-q']);
  const exCode = await new Promise((r) => ex.on('exit', r));
  check(exCode === 0, `--export writes ${exp}`);
  // Port 0: the system picks a free one, and http.server prints it once it is listening.
  const py = spawn('python3', ['-u', '-m', 'http.server', '0', '--bind', '127.0.0.1', '--directory', exp],
    { stdio: ['ignore', 'pipe', 'ignore'] });
  const port = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error('python3 -m http.server did not start: ' + text)), 20000);
    py.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/port (\d+)/);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
  });
  try {
    const p4 = await openPage(`http://127.0.0.1:${port}/`);
    await p4.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.photoOpacity === 1, null, { timeout: 15000 });
    check(photoDifference(await shot(p4, '9_export'), photoOf(0)) < 2, 'the exported site shows photo 0');
    await drag(p4, 100);
    await p4.waitForFunction(() => window.__viewer.photoOpacity === 0);
    check(objectFraction(await shot(p4, '9_export_3d')) > 0.03, 'the exported site shows the model after a drag');
    await p4.close();
  } finally {
    py.kill();
  }
} catch (e) {
  console.log('FAIL ' + (e.stack || e));
  failures++;
} finally {
  await browser.close();
  stopAllViews();
}
check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
process.exit(failures ? 1 : 0);

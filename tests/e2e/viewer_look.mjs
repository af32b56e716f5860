// The viewer's look (issue 14, parts 3 and 4) in headless Chromium:
//   node viewer_look.mjs TEXFORGE MODEL.glb PHOTOS_DIR [--bench LIGHTINGS] [--shots DIR]
// PHOTOS_DIR: cameras.json + images/ + masks/ of renderings of MODEL (texforge render --frames),
// i.e. photos whose colours the 3D view at each camera should reproduce.
// 1. Colour: PSNR of the 3D view at each photographed camera vs the photo inside its mask (eroded
//    by a pixel), for the old default (Studio) and the new one (photo-textured: "As photographed"),
//    plus the share of in-mask pixels that the photo has below 250 and the 3D view clips to 255.
//    --bench studio,flat,...: measures those lightings (a lighting name may end in +TONEMAP) only.
// 2. One background: the 3D view's background is the photos' (no flip at a snap).
// 3. Smooth shading: no material is flat-shaded (the GLB may have no normals).
// 4. --ui minimal hides the panel; --start-view AZ,EL and a photo name; the panel offers only what
//    the model has.
// 5. Lens distortion: the photos distorted here with a strong radial lens (dist in cameras.json):
//    at each snapped camera the viewer's 3D silhouette vs the silhouette of the photo it shows
//    (IoU >= 0.99), and the same against the raw distorted photo (what the viewer showed before).
// 6. Rest detection by time: a drag that ends near a photo snaps within a bounded time.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { startView, stopView, stopAllViews } from './lib/view_server.mjs';
import { decodePNG, encodePNG, rgbAt } from './png.mjs';

const args = process.argv.slice(2);
const [texforge, model, photos] = args;
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : null; };
const bench = opt('--bench');
const shots = opt('--shots');
let failures = 0;
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures++; };

const startServer = (extra, glb = model) => startView(texforge, [glb, ...extra]);
const stopServer = stopView;

const distortDir = opt('--distort') || photos;  // renderings (with masks) for part 5
const readCams = (dir) => JSON.parse(fs.readFileSync(path.join(dir, 'cameras.json'), 'utf8'));
const cams = readCams(photos);
let W = cams.images[0].width || cams.width, H = cams.images[0].height || cams.height;
const png = (p) => decodePNG(fs.readFileSync(p));
const photoOf = (i) => png(path.join(photos, cams.images[i].image));
const maskIn = (dir, c) => png(path.join(dir, 'masks', path.basename(c.image).replace(/\.[^.]+$/, '.png')));
const maskOf = (i) => maskIn(photos, cams.images[i]);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
async function openPage(url, viewport = { width: W, height: H }) {
  const page = await browser.newPage({ viewport, deviceScaleFactor: 1 });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  await page.goto(url);
  await page.waitForFunction(() => window.__viewer && (window.__viewer.ready || window.__viewer.state === 'error'), null, { timeout: 60000 });
  return page;
}
const viewer = (page, expr) => page.evaluate(`window.__viewer.${expr}`);
async function settle(page) {
  const f = await viewer(page, 'frames');
  await page.waitForFunction((n) => window.__viewer.frames > n + 3, f);
}
async function snapTo(page, k) {
  await page.evaluate((i) => window.__viewer.snapTo(i), k);
  await page.waitForFunction((i) => window.__viewer.state === 'photo' && window.__viewer.snappedView === i &&
    window.__viewer.photoOpacity === 1, k, { timeout: 60000 });
}
// The screenshot of the 3D model (photo hidden) and of the photo as shown, at snapped view k.
async function snapShots(page, k, name) {
  await snapTo(page, k);
  const photoShown = decodePNG(await page.screenshot());
  await page.evaluate(() => window.__viewer.peekModel(true));
  await settle(page);
  const buf = await page.screenshot();
  await page.evaluate(() => window.__viewer.peekModel(false));
  if (shots && name) fs.writeFileSync(path.join(shots, name + '.png'), buf);
  return { model: decodePNG(buf), photoShown };
}

// PSNR (dB) of img vs photo over the mask eroded by one pixel; clipped: the share of those pixels
// whose photo colour has every channel < 250 and whose 3D colour has every channel >= 254.
function colourMatch(img, photo, mask) {
  let se = 0, n = 0, clipped = 0;
  const inside = (x, y) => x >= 0 && y >= 0 && x < W && y < H && rgbAt(mask, x, y)[0] >= 128;
  for (let y = 0; y < H; y++)
    for (let x = 0; x < W; x++) {
      if (!(inside(x, y) && inside(x - 1, y) && inside(x + 1, y) && inside(x, y - 1) && inside(x, y + 1))) continue;
      const a = rgbAt(img, x, y), b = rgbAt(photo, x, y);
      for (let c = 0; c < 3; c++) se += (a[c] - b[c]) ** 2;
      if (b.every((q) => q < 250) && a.every((q) => q >= 254)) clipped++;
      n++;
    }
  return { psnr: 10 * Math.log10((255 * 255) / Math.max(1e-9, se / (3 * n))), clipped: clipped / n };
}
// Silhouette IoU of two pictures' foregrounds: pixels further from the background colour than half
// the picture's largest distance (the middle of the anti-aliased or resampled edge).
function iou(a, bgA, b, bgB) {
  const w = a.width, h = a.height;
  const d = (img, bg, x, y) => { const c = rgbAt(img, x, y); return Math.abs(c[0] - bg[0]) + Math.abs(c[1] - bg[1]) + Math.abs(c[2] - bg[2]); };
  const half = (img, bg) => { let m = 0; for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) m = Math.max(m, d(img, bg, x, y)); return m / 2; };
  const ta = half(a, bgA), tb = half(b, bgB);
  const fg = (img, bg, x, y) => d(img, bg, x, y) > (img === a ? ta : tb);
  let inter = 0, uni = 0;
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      const p = fg(a, bgA, x, y), q = fg(b, bgB, x, y);
      if (p && q) inter++;
      if (p || q) uni++;
    }
  return uni ? inter / uni : 0;
}
const mean = (xs) => xs.reduce((s, x) => s + x, 0) / xs.length;

// Sets a <select> of the panel (hidden in --ui minimal) as the user would.
const choose = (page, id, value) => page.evaluate(([i, val]) => {
  const el = document.getElementById(i);
  el.value = val;
  el.dispatchEvent(new Event('change'));
}, [id, value]);

async function measure(url, lighting, label, views = cams.images.length, reuse = null) {
  const [light, tonemap] = lighting ? lighting.split('+') : [null, null];
  const q = new URLSearchParams({ ui: 'minimal' });
  if (light) q.set('lighting', light);
  if (tonemap) q.set('tonemap', tonemap);
  const page = reuse || await openPage(`${url}?${q}`);
  // (an older viewer without --ui: hide its panel by hand, as viewer_real.mjs does)
  await page.evaluate(() => { for (const id of ['panel', 'status']) document.getElementById(id).style.visibility = 'hidden'; });
  if (reuse && light) await choose(page, 'lighting', light);
  const rows = [];
  for (let k = 0; k < views; k++) {
    const { model: img } = await snapShots(page, k, k === 0 ? `look_${label}_${k}` : null);
    rows.push(colourMatch(img, photoOf(k), maskOf(k)));
  }
  const state = { lighting: await viewer(page, 'lighting'), background: await viewer(page, 'background'),
    photoTextured: await viewer(page, 'photoTextured'), flat: await page.evaluate(() => window.__viewer.flatShaded) };
  if (!reuse) await page.close();
  console.log(`${label.padEnd(16)} PSNR per camera ${rows.map((r) => r.psnr.toFixed(2)).join(' ')}  mean ${mean(rows.map((r) => r.psnr)).toFixed(2)} dB` +
    `  clipped ${(100 * mean(rows.map((r) => r.clipped))).toFixed(2)}%`);
  return { rows, state, psnr: mean(rows.map((r) => r.psnr)), clipped: mean(rows.map((r) => r.clipped)) };
}

// Radial distortion of a picture: each output (distorted) pixel samples the pinhole picture at
// the undistorted point (fixed-point inverse of OpenCV's model, as core/camera.cpp).
function distortPicture(img, K, dist) {
  const [fx, , cx] = K[0], [, fy, cy] = K[1];
  const [k1, k2, p1, p2, k3] = dist;
  const out = Buffer.alloc(W * H * 3);
  for (let y = 0; y < H; y++)
    for (let x = 0; x < W; x++) {
      const xd = (x + 0.5 - cx) / fx, yd = (y + 0.5 - cy) / fy;
      let u = xd, v = yd;
      for (let it = 0; it < 40; it++) {
        const r2 = u * u + v * v, radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
        u = (xd - (2 * p1 * u * v + p2 * (r2 + 2 * u * u))) / radial;
        v = (yd - (p1 * (r2 + 2 * v * v) + 2 * p2 * u * v)) / radial;
      }
      const sx = u * fx + cx - 0.5, sy = v * fy + cy - 0.5;
      const x0 = Math.floor(sx), y0 = Math.floor(sy), a = sx - x0, b = sy - y0;
      const at = (px, py, c) => (px < 0 || py < 0 || px >= W || py >= H ? 0 : rgbAt(img, px, py)[c]);
      for (let c = 0; c < 3; c++)
        out[(y * W + x) * 3 + c] = Math.round((at(x0, y0, c) * (1 - a) + at(x0 + 1, y0, c) * a) * (1 - b) +
          (at(x0, y0 + 1, c) * (1 - a) + at(x0 + 1, y0 + 1, c) * a) * b);
    }
  return decodePNG(encodePNG(W, H, out));
}

try {
  const s = await startServer(['--photos', path.join(photos, 'cameras.json')]);
  if (bench) {
    for (const l of bench.split(',')) await measure(s.url, l, l);
    await stopServer(s);
  } else {
    // ---- 1. colour at each photographed camera: before (Studio) and after (the default) ----
    // The default first (the page as it opens), then the old default (Studio) on the same page.
    const p1 = await openPage(`${s.url}?ui=minimal`);
    const after = await measure(s.url, null, 'after (default)', 4, p1);
    const before = await measure(s.url, 'studio', 'before (studio)', 4, p1);
    await p1.close();
    check(after.state.photoTextured && after.state.lighting === 'photo', `photo-textured asset defaults to "As photographed" (${after.state.lighting})`);
    check(after.psnr >= before.psnr + 3 && after.psnr >= 25, `PSNR inside the silhouette: ${before.psnr.toFixed(2)} -> ${after.psnr.toFixed(2)} dB (goal +3 dB, >= 25)`);
    check(after.clipped < 0.005, `no cream-white clipped to white: ${(100 * before.clipped).toFixed(2)}% -> ${(100 * after.clipped).toFixed(2)}% of the silhouette`);
    check(!after.state.flat && !before.state.flat, 'no material is flat-shaded (the viewer computes normals for a GLB without them)');
    // ---- 2. one background ----
    const bg = rgbAt(photoOf(0), 0, 0);
    check(after.state.background.every((c, i) => Math.abs(c - bg[i]) <= 2), `the 3D background is the photos' (${after.state.background} vs ${bg})`);
    // ---- 6. rest by time: a drag ending 2 deg from photo 1 snaps to it ----
    const page = await openPage(s.url + '?ui=minimal', { width: 640, height: 480 });
    await page.waitForFunction(() => window.__viewer.state === 'photo');
    const t0 = Date.now();
    await page.mouse.move(300, 240);
    await page.mouse.down();
    const step = (360 / cams.images.length - 2) * (480 / 360) / 8;  // OrbitControls: canvas height = 360 deg
    for (let i = 1; i <= 8; i++) await page.mouse.move(300 - i * step, 240);
    await page.mouse.up();
    const snapped = await page.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.snappedView > 0, null, { timeout: 20000 })
      .then(() => true, () => false);
    const last = await viewer(page, 'lastRest');
    check(snapped, `a drag ending ${last ? last.degrees.toFixed(1) : '?'} deg from a photo snaps to it (${Date.now() - t0} ms, photo ${await viewer(page, 'snappedView')})`);
    await page.close();
    await stopServer(s);

    // ---- 4. --ui minimal, --start-view, a panel with only what the model has ----
    const s2 = await startServer(['--ui', 'minimal', '--start-view', '90,20']);
    const p2 = await openPage(s2.url, { width: 480, height: 360 });
    check(await p2.evaluate(() => document.getElementById('panel').offsetParent === null), '--ui minimal hides the panel');
    const az = await viewer(p2, 'azimuth');
    check(Math.abs(az - 90) < 1 && await viewer(p2, 'state') === 'orbit', `--start-view 90,20 starts at azimuth ${az.toFixed(1)}`);
    await p2.close();
    await stopServer(s2);
    const s3 = await startServer([]);
    const p3 = await openPage(s3.url, { width: 480, height: 360 });
    const hidden = await p3.evaluate(() => ({
      normalmap: document.getElementById('normalmap').closest('label').offsetParent === null,
      presentation: document.getElementById('presentation').closest('label').offsetParent === null,
      occlusion: document.querySelector('#mode option[value=occlusion]').hidden,
      panel: document.getElementById('panel').offsetParent === null,
    }));
    check(!hidden.panel && hidden.normalmap && hidden.presentation && hidden.occlusion,
      `without photos or maps the panel offers no presentation, normal-map or occlusion controls (${JSON.stringify(hidden)})`);
    check(await viewer(p3, 'lighting') === 'studio', `a model without photos keeps the Studio light (${await viewer(p3, 'lighting')})`);
    await p3.close();
    await stopServer(s3);
    const s4 = await startServer(['--photos', path.join(photos, 'cameras.json'), '--start-view', cams.images[2].name]);
    const p4 = await openPage(s4.url, { width: 480, height: 360 });
    const start2 = await p4.waitForFunction(() => window.__viewer.state === 'photo' && window.__viewer.snappedView === 2, null, { timeout: 10000 })
      .then(() => true, () => false);
    check(start2, `--start-view ${cams.images[2].name} starts on that photo`);
    await p4.close();
    await stopServer(s4);
    const bad = spawn(texforge, ['view', model, '--start-view', 'nowhere', '--no-browser'], { stdio: ['ignore', 'ignore', 'pipe'] });
    let badErr = '';
    bad.stderr.on('data', (d) => { badErr += d; });
    const badCode = await new Promise((r) => bad.on('exit', r));
    check(badCode !== 0 && /start-view/.test(badErr), `a bad --start-view is refused (exit ${badCode}: ${badErr.trim()})`);

    // ---- 5. lens distortion: photos (the masks, for exact silhouettes) under a strong radial lens ----
    const dist = [-0.35, 0.08, 0, 0, 0];
    const ddir = fs.mkdtempSync(path.join(os.tmpdir(), 'texforge_look_'));
    fs.mkdirSync(path.join(ddir, 'images'));
    const src = readCams(distortDir);
    W = src.images[0].width || src.width; H = src.images[0].height || src.height;
    const dcams = { ...src, images: src.images.map((c, i) => {
      const name = `d${i}.png`;
      const d = distortPicture(maskIn(distortDir, c), c.K, dist);
      fs.writeFileSync(path.join(ddir, 'images', name), encodePNG(W, H, Buffer.from(
        Array.from({ length: W * H * 3 }, (_, j) => d.data[Math.floor(j / 3) * d.channels + (j % 3)]))));
      return { ...c, name, image: 'images/' + name, dist };
    }) };
    fs.writeFileSync(path.join(ddir, 'cameras.json'), JSON.stringify(dcams));
    const s5 = await startServer(['--photos', path.join(ddir, 'cameras.json')]);
    const p5 = await openPage(`${s5.url}?ui=minimal&lighting=flat`);
    await choose(p5, 'mode', 'shaded');
    const black = [0, 0, 0];
    const rows = [];
    for (let k = 0; k < Math.min(3, dcams.images.length); k++) {
      const { model: m, photoShown } = await snapShots(p5, k, k === 1 ? 'look_distorted_model_1' : null);
      if (shots && k === 1) fs.writeFileSync(path.join(shots, 'look_distorted_photo_1.png'), encodePNG(W, H, Buffer.from(
        Array.from({ length: W * H * 3 }, (_, j) => photoShown.data[Math.floor(j / 3) * photoShown.channels + (j % 3)]))));
      const bgK = await viewer(p5, 'background');
      rows.push({ shown: iou(m, bgK, photoShown, bgK), raw: iou(m, bgK, png(path.join(ddir, dcams.images[k].image)), black) });
    }
    await p5.close();
    await stopServer(s5);
    fs.rmSync(ddir, { recursive: true, force: true });
    console.log(`distortion k1 ${dist[0]} k2 ${dist[1]}: silhouette IoU per camera, 3D vs photo as shown: ${rows.map((r) => r.shown.toFixed(4)).join(' ')}`);
    console.log(`                     3D vs the raw distorted photo (before: no undistortion): ${rows.map((r) => r.raw.toFixed(4)).join(' ')}`);
    const minShown = Math.min(...rows.map((r) => r.shown));
    check(minShown >= 0.99, `under lens distortion the snapped 3D view lines up with the photo shown (min IoU ${minShown.toFixed(4)} >= 0.99)`);
    check(mean(rows.map((r) => r.raw)) < 0.98, `... while the raw distorted photo would not (mean IoU ${mean(rows.map((r) => r.raw)).toFixed(4)}): the test can fail`);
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

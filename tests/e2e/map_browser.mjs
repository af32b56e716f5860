// Browser test of `texforge map` in real headless Chromium (playwright-core + Debian's chromium).
//   node map_browser.mjs TEXFORGE TMP OUT_DIR
// TMP (map_browser.sh): spot.wrl, photo.bmp (a rendering of Spot), picks.json (three vertices and
// the pixels the rendering camera sees them at), empty.wrl, broken.wrl, broken.bmp, notes.txt.
// Checks: no console errors; each of the paper's error cases (wrong type, empty path, empty file,
// parse error, image load error) shows its message and leaves the page working; a dropped .wrl
// and a .bmp from the file input load; clicks on the mesh snap to the intended vertices, clicks on
// the photo give the intended pixels; Map stays disabled until 3 pairs (perspective: 6); Map
// textures the mesh (its pixels take the photo's colours) with small residuals; the move /
// rotate / zoom buttons change the view; Save writes TMP/saved.glb + saved.landmarks.json; a
// marker drag moves a point and Delete removes a pair.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { decodePNG, rgbAt } from './png.mjs';

const [texforge, tmp, out] = process.argv.slice(2);
const W = 960, H = 500, BG = [232, 232, 232];
const picks = JSON.parse(fs.readFileSync(path.join(tmp, 'picks.json'), 'utf8'));
let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
};

function startServer(args) {
  const child = spawn(texforge, ['map', '--no-browser', ...args], { stdio: ['ignore', 'pipe', 'pipe'] });
  let err = '';
  child.stderr.on('data', (d) => { err += d; });
  return new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error('no URL from texforge map: ' + text + err)), 20000);
    child.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/(http:\/\/[^\s]+)/);
      if (m) { clearTimeout(timer); resolve({ child, url: m[1] }); }
    });
    child.on('exit', (code) => { clearTimeout(timer); reject(new Error(`texforge map exited ${code}: ${err}`)); });
  });
}

const state = (page, key) => page.evaluate((k) => window.__map[k], key);
const message = (page) => page.evaluate(() => ({ text: window.__map.message, error: window.__map.error }));
async function waitMessage(page, before) {
  await page.waitForFunction((b) => window.__map.message !== b && !/^loading|^mapping/.test(window.__map.message), before,
    { timeout: 20000 });
  return message(page);
}

// The mesh canvas as pixels (from a page screenshot).
async function meshShot(page, name) {
  await page.waitForTimeout(100);  // a few frames
  const [x, y, w, h] = await page.evaluate(() => window.__map.meshRect());
  const buf = await page.screenshot({ clip: { x, y, width: w, height: h - 90 } });  // above the button grid
  if (name) fs.writeFileSync(path.join(out, name + '.png'), buf);
  return decodePNG(buf);
}
// Background: the page's grey, or the rendering's white (also the texture's fill at silhouettes).
const isBg = (c) => Math.abs(c[0] - BG[0]) + Math.abs(c[1] - BG[1]) + Math.abs(c[2] - BG[2]) <= 12 || Math.min(...c) >= 245;
// Mean colour and mean chroma (max - min channel) of the non-background pixels.
function objectStats(img) {
  let n = 0;
  const sum = [0, 0, 0];
  let chroma = 0;
  for (let y = 0; y < img.height; y += 2)
    for (let x = 0; x < img.width; x += 2) {
      const c = rgbAt(img, x, y);
      if (isBg(c)) continue;
      n++;
      for (let k = 0; k < 3; k++) sum[k] += c[k];
      chroma += Math.max(...c) - Math.min(...c);
    }
  return { fraction: n / ((img.width / 2) * (img.height / 2)), mean: sum.map((s) => s / Math.max(1, n)), chroma: chroma / Math.max(1, n) };
}
function changedFraction(a, b) {
  let n = 0, total = 0;
  for (let y = 0; y < Math.min(a.height, b.height); y += 2)
    for (let x = 0; x < Math.min(a.width, b.width); x += 2) {
      const p = rgbAt(a, x, y), q = rgbAt(b, x, y);
      if (Math.abs(p[0] - q[0]) + Math.abs(p[1] - q[1]) + Math.abs(p[2] - q[2]) > 24) n++;
      total++;
    }
  return n / total;
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
let server = null;
try {
  server = await startServer(['-o', path.join(tmp, 'saved.glb'), '--resolution', '256']);
  const page = await browser.newPage({ viewport: { width: W, height: H }, deviceScaleFactor: 1 });
  // Chromium logs every 4xx as a console error; the 'response' handler below judges those.
  page.on('console', (m) => {
    if (m.type() === 'error' && !/Failed to load resource: the server responded with a status of 4\d\d/.test(m.text())) errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  // 4xx answers of the API are the error cases under test; anything else would be a failure.
  page.on('response', (r) => { if (r.status() >= 500 || (r.status() >= 400 && !r.url().includes('/api/'))) errors.push(`HTTP ${r.status()}: ${r.url()}`); });
  const t0 = Date.now();
  await page.goto(server.url);
  await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 30000 });
  check(await page.evaluate(() => document.body.dataset.state) === 'map', 'the page starts in mapping mode');
  check(await page.isDisabled('#map-run'), `Map disabled before anything is loaded: "${await page.textContent('#map-reason')}"`);

  // ---- the paper's error cases: each a message, the page keeps working ----
  const meshInput = page.locator('#mesh-file'), photoInput = page.locator('#photo-file');
  const cases = [
    ['wrong type', meshInput, 'notes.txt', /notes\.txt: not a mesh file/],
    ['empty file', meshInput, 'empty.wrl', /empty\.wrl: the file is empty/],
    ['parse error', meshInput, 'broken.wrl', /broken\.wrl/],
    ['image load error', photoInput, 'broken.bmp', /image load error.*broken\.bmp|broken\.bmp.*image load error/],
    ['photo of the wrong type', photoInput, 'spot.wrl', /spot\.wrl: not a photo file/],
  ];
  for (const [what, input, file, re] of cases) {
    const before = (await message(page)).text;
    await input.setInputFiles(path.join(tmp, file));
    const m = await waitMessage(page, before);
    check(m.error && re.test(m.text), `${what} (${file}): "${m.text}"`);
  }
  {
    // Empty path: a file chooser closed without a file (the input's change with no file).
    const before = (await message(page)).text;
    await page.evaluate(() => document.getElementById('mesh-file').dispatchEvent(new Event('change')));
    const m = await waitMessage(page, before);
    check(m.error && /empty path/.test(m.text), `empty path: "${m.text}"`);
    const m2 = await page.evaluate(async () => (await (await fetch('api/mesh', { method: 'POST', body: 'x' })).json()).error);
    check(/empty path/.test(m2 || ''), `the API refuses an upload without a name too: "${m2}"`);
  }
  check(!(await state(page, 'mesh')) && !(await state(page, 'photo')), 'nothing loaded after the error cases');

  // ---- load: the mesh by drag and drop, the photo through the file input ----
  {
    const before = (await message(page)).text;
    const bytes = [...fs.readFileSync(path.join(tmp, 'spot.wrl'))];
    await page.evaluate((b) => {
      const dt = new DataTransfer();
      dt.items.add(new File([new Uint8Array(b)], 'spot.wrl'));
      const pane = document.getElementById('mesh-pane');
      pane.dispatchEvent(new DragEvent('dragover', { dataTransfer: dt, bubbles: true, cancelable: true }));
      pane.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, bytes);
    const m = await waitMessage(page, before);
    const mesh = await state(page, 'mesh');
    check(!m.error && mesh && mesh.name === 'spot.wrl' && mesh.vertices > 1000, `a dropped .wrl loads: "${m.text}"`);
  }
  {
    const before = (await message(page)).text;
    await photoInput.setInputFiles(path.join(tmp, 'photo.bmp'));
    const m = await waitMessage(page, before);
    const photo = await state(page, 'photo');
    check(!m.error && photo && photo.width === picks.width && photo.height === picks.height, `a .bmp from the file input loads: "${m.text}"`);
  }
  // The page's vertex ids are the mesh's own (what the landmarks name).
  let same = true;
  for (const p of picks.picks) {
    const q = await page.evaluate((id) => window.__map.vertexPosition(id), p.vertex);
    if (q.some((c, k) => Math.abs(c - p.position[k]) > 1e-4)) same = false;
  }
  check(same, 'vertex ids in the page are the mesh file\'s');
  const before = await meshShot(page, 'map_1_loaded');
  const s0 = objectStats(before);
  check(s0.fraction > 0.05, `mesh visible: ${(100 * s0.fraction).toFixed(1)}% of the canvas`);

  // ---- 3 + 3 clicks ----
  for (const [i, p] of picks.picks.entries()) {
    const c = await page.evaluate((id) => window.__map.vertexClient(id), p.vertex);
    await page.mouse.click(c.x, c.y);
    const got = (await state(page, 'pairs'))[i];
    check(got && got.vertex === p.vertex, `mesh click ${i + 1} snaps to vertex ${p.vertex} (got ${got && got.vertex})`);
    const q = await page.evaluate(([x, y]) => window.__map.pixelClient(x, y), p.pixel);
    await page.mouse.click(Math.round(q.x), Math.round(q.y));
    const px = (await state(page, 'pairs'))[i].pixel;
    const d = px ? Math.hypot(px[0] - p.pixel[0], px[1] - p.pixel[1]) : Infinity;
    check(d < 1.5, `photo click ${i + 1} at (${p.pixel.map((v) => v.toFixed(1))}) gives (${px && px.map((v) => v.toFixed(1))}), ${d.toFixed(2)} px off`);
  }
  // Zoomed in 4 steps about the first point: the marker stays on it, a click is finer.
  {
    const p = picks.picks[0];
    const q = await page.evaluate(([x, y]) => window.__map.pixelClient(x, y), p.pixel);
    await page.mouse.move(q.x + 15, q.y + 15);
    for (let k = 0; k < 4; k++) await page.mouse.wheel(0, -100);
    await page.waitForFunction(() => Number(document.body.dataset.photoZoom) > 2.4, null, { timeout: 5000 });
    const mk = await page.locator('#photo-marks .mk').first().boundingBox();
    const q2 = await page.evaluate(([x, y]) => window.__map.pixelClient(x, y), (await state(page, 'pairs'))[0].pixel);
    check(Math.hypot(mk.x + mk.width / 2 - q2.x, mk.y + mk.height / 2 - q2.y) < 1.5,
      `wheel zooms the photo (${await page.evaluate(() => document.body.dataset.photoZoom)}x) and marker 1 stays on its pixel`);
    const before = (await state(page, 'pairs'))[0].pixel;
    const mkc = [mk.x + mk.width / 2, mk.y + mk.height / 2];
    await page.mouse.move(mkc[0], mkc[1]);
    await page.mouse.down();
    await page.mouse.move(mkc[0] + 2.6, mkc[1] + 2, { steps: 2 });
    await page.mouse.up();
    const moved = (await state(page, 'pairs'))[0].pixel;
    const dpx = Math.hypot(moved[0] - before[0], moved[1] - before[1]);
    check(dpx > 0.3 && dpx < 2.5, `zoomed in, a 3-pixel marker drag moves the point by ${dpx.toFixed(2)} photo pixels`);
    // Put it back exactly (at 1x a click could not be this precise) and zoom out again.
    await page.mouse.move(mkc[0] + 2.6, mkc[1] + 2);
    await page.mouse.down();
    await page.mouse.move(mkc[0], mkc[1], { steps: 2 });
    await page.mouse.up();
    const back = (await state(page, 'pairs'))[0].pixel;
    // Pointer events land on whole CSS pixels: zoomed in, that is a fraction of a photo pixel.
    const err = Math.hypot(back[0] - before[0], back[1] - before[1]);
    const cssPx = await page.evaluate(() => window.__map.photo.width / document.getElementById('photo-img').getBoundingClientRect().width);
    check(err <= Math.SQRT2 * cssPx + 1e-6 && cssPx < 0.6, `and back to within ${err.toFixed(2)} photo pixels (one CSS pixel is ${cssPx.toFixed(2)} here)`);
    for (let k = 0; k < 6; k++) await page.mouse.wheel(0, 100);
    await page.waitForFunction(() => Number(document.body.dataset.photoZoom) === 1, null, { timeout: 5000 });
  }
  check(await page.locator('#mesh-marks .mk').count() === 3 && await page.locator('#photo-marks .mk').count() === 3,
    'three numbered markers on each side');
  await page.selectOption('#projection', 'perspective');
  const reason = await page.textContent('#map-reason');
  check(await page.isDisabled('#map-run') && /6/.test(reason), `perspective with 3 pairs: Map disabled, "${reason}"`);
  await page.selectOption('#projection', 'parallel');
  check(!(await page.isDisabled('#map-run')), 'parallel with 3 pairs: Map enabled');

  // ---- Map ----
  const tMap = Date.now();
  await page.click('#map-run');
  await page.waitForFunction(() => document.body.dataset.mapped !== '0' || window.__map.error, null, { timeout: 60000 });
  const mapped = await state(page, 'mapped');
  const mapMs = Date.now() - tMap;
  check(mapped && !(await state(page, 'error')), `Map answers (${mapMs} ms): ${await state(page, 'message')}`);
  if (mapped) {
    check(mapped.residual_px.length === 3 && mapped.residual_px.every((r) => r < 1), `residuals ${mapped.residual_px.map((r) => r.toFixed(3))} px`);
    check(mapped.camera === 'parallel' && mapped.warnings.some((w) => /exactly/.test(w)), `parallel camera; 3 points: the exact-fit note is shown`);
    check(mapped.facing > 0.5, `the fit sees the mesh's front (facing ${mapped.facing.toFixed(2)})`);
  }
  check(await state(page, 'textured'), 'the textured mesh is shown at once');
  const after = await meshShot(page, 'map_2_mapped');
  const s1 = objectStats(after);
  const photoShot = decodePNG(await page.locator('#photo-img').screenshot());
  const sp = objectStats(photoShot);
  const dist = Math.hypot(...s1.mean.map((v, k) => v - sp.mean[k]));
  check(changedFraction(before, after) > 0.1 && s1.chroma > s0.chroma + 15,
    `the mesh takes colour: chroma ${s0.chroma.toFixed(1)} -> ${s1.chroma.toFixed(1)}, ${(100 * changedFraction(before, after)).toFixed(1)}% of pixels changed`);
  check(dist < 45, `its mean colour (${s1.mean.map((v) => v.toFixed(0))}) is the photo's (${sp.mean.map((v) => v.toFixed(0))}): distance ${dist.toFixed(1)}`);
  const rows = await page.evaluate(() => [...document.querySelectorAll('#pairs tbody tr')].map((tr) => [...tr.cells].map((c) => c.textContent).join(' ')));
  check(rows.length === 3 && rows.every((r) => / px$/.test(r)), `the pair list shows each point's error: ${rows.join(' | ')}`);
  if (process.env.MAP_SCREENSHOT) await page.screenshot({ path: process.env.MAP_SCREENSHOT });

  // ---- move / rotate / zoom buttons ----
  let prev = after;
  for (const [sel, what] of [['[data-nav=rotate][data-axis=y][data-sign="1"]', 'rotate +Y'], ['[data-nav=zoom][data-sign="1"]', 'zoom +'],
    ['[data-nav=move][data-axis=x][data-sign="1"]', 'move +X'], ['[data-nav=rotate][data-axis=z][data-sign="-1"]', 'rotate -Z']]) {
    await page.click('#nav ' + sel);
    const b = await meshShot(page);
    check(changedFraction(prev, b) > 0.01, `${what} changes the view (${(100 * changedFraction(prev, b)).toFixed(1)}%)`);
    prev = b;
  }
  await page.click('#nav [data-nav=reset]');
  const back = await meshShot(page, 'map_3_reset');
  check(changedFraction(after, back) < 0.02, `Reset view is the front view again (${(100 * changedFraction(after, back)).toFixed(1)}% differ)`);

  // ---- Save ----
  {
    const beforeMsg = (await message(page)).text;
    await page.click('#map-save');
    const m = await waitMessage(page, beforeMsg);
    const saved = await page.evaluate(() => document.body.dataset.saved || '');
    check(!m.error && saved.includes('saved.glb') && saved.includes('saved.landmarks.json'), `Save: "${m.text}"`);
    const lm = JSON.parse(fs.readFileSync(path.join(tmp, 'saved.landmarks.json'), 'utf8'));
    check(lm.landmarks.length === 3 && lm.landmarks.every((l, i) => l.vertex === picks.picks[i].vertex) && lm.landmark_model === 'orthographic',
      'saved landmarks: the three vertices, orthographic');
    const dl = await page.evaluate(async () => {
      const r = await fetch(document.getElementById('map-download').href);
      const b = new Uint8Array(await r.arrayBuffer());
      return String.fromCharCode(...b.slice(0, 4)) + ' ' + b.length;
    });
    check(dl.startsWith('glTF'), `the Download link gives the GLB (${dl} bytes)`);
  }

  // ---- edit: drag a photo marker, delete a pair ----
  {
    // The layout may still move (the Save message, the Download link): drag where the marker is
    // once two frames agree.
    const mk = page.locator('#photo-marks .mk').nth(2);
    let box = await mk.boundingBox();
    for (let k = 0; k < 20; k++) {
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const b = await mk.boundingBox();
      if (b && box && b.x === box.x && b.y === box.y) break;
      box = b;
    }
    const p0 = (await state(page, 'pairs'))[2].pixel;
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 20, box.y + box.height / 2 + 10, { steps: 4 });
    await page.mouse.up();
    const p1 = (await state(page, 'pairs'))[2].pixel;
    check(p1[0] > p0[0] + 5 && p1[1] > p0[1] + 2, `dragging photo marker 3 moves its pixel (${p0.map((v) => v.toFixed(1))} -> ${p1.map((v) => v.toFixed(1))})`);
    check(await state(page, 'selected') === 2, 'the dragged pair is selected');
    await page.keyboard.press('Delete');
    const n = (await state(page, 'pairs')).length;
    check(n === 2 && await page.isDisabled('#map-run'), `Delete removes it: ${n} pairs, Map disabled ("${await page.textContent('#map-reason')}")`);
  }
  console.log(`note: Map took ${mapMs} ms; page session ${((Date.now() - t0) / 1000).toFixed(1)} s`);
} catch (e) {
  failures++;
  console.log('FAIL ' + (e.stack || e));
} finally {
  await browser.close();
  if (server) server.child.kill('SIGINT');
}
check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
process.exit(failures ? 1 : 0);

// The embed's presentation mode under strong lens distortion, from file:// (issue 14):
//   node embed_present.mjs TEXFORGE DIR [--shots OUT]
// DIR: plain.glb (an untextured model) and wide/ (texforge render --frames of it: cameras.json,
// images/, masks/, black background). Here the photos and masks are pushed through a strong
// radial lens (k1 -0.35, k2 0.08: ~15% at the edge; "dist" in the cameras), then
// `texforge view plain.glb --photos ... --masks ... --export E --embed --embed-background 0,0,255`.
// Checks, on a page of the snippet opened from file://:
// 1. at each snapped camera the 3D silhouette lines up with the photo shown (IoU >= 0.99), and
//    would not with the raw distorted photo (the test can fail);
// 2. one background: the photo as shown and the 3D view have the element's background colour;
// 3. rest by time: a small drag off a photo snaps back to it no sooner than the rest time (250 ms)
//    after the last camera change, and within a few seconds;
// 4. no console errors.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { decodePNG, encodePNG, rgbAt } from './png.mjs';
import { distortPicture, silhouetteIoU } from './lens.mjs';

const args = process.argv.slice(2);
const [texforge, dir] = args;
const shots = args.includes('--shots') ? args[args.indexOf('--shots') + 1] : null;
let failures = 0;
const T0 = Date.now();
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} [${((Date.now() - T0) / 1000).toFixed(1)}s] ${what}`);
  if (!ok) failures++;
};
const png = (p) => decodePNG(fs.readFileSync(p));

// ---- the distorted photo set ----
const dist = [-0.35, 0.08, 0, 0, 0];
const wide = path.join(dir, 'wide'), ddir = path.join(dir, 'distorted');
for (const sub of ['images', 'masks']) fs.mkdirSync(path.join(ddir, sub), { recursive: true });
const src = JSON.parse(fs.readFileSync(path.join(wide, 'cameras.json'), 'utf8'));
const W = src.images[0].width || src.width, H = src.images[0].height || src.height;
const rawMasks = [];
const dcams = { ...src, images: src.images.map((c, i) => {
  const name = `d${i}.png`;
  fs.writeFileSync(path.join(ddir, 'images', name), distortPicture(png(path.join(wide, c.image)), c.K, dist).png);
  const m = distortPicture(png(path.join(wide, 'masks', path.basename(c.image).replace(/\.[^.]+$/, '.png'))), c.K, dist);
  fs.writeFileSync(path.join(ddir, 'masks', name), m.png);
  rawMasks.push(m.image);
  return { ...c, name, image: 'images/' + name, dist };
}) };
fs.writeFileSync(path.join(ddir, 'cameras.json'), JSON.stringify(dcams));
const exp = path.join(dir, 'embed');
const r = spawnSync(texforge, ['view', path.join(dir, 'plain.glb'), '--photos', path.join(ddir, 'cameras.json'), '--masks',
  path.join(ddir, 'masks'), '--export', exp, '--embed', '--embed-size', `${W}x${H}`, '--embed-background', '0,0,255', '-q'], { encoding: 'utf8' });
check(r.status === 0, `view --export --embed with distorted photos and masks (${r.status}: ${r.stderr.trim() || 'ok'})`);
const views = JSON.parse(fs.readFileSync(path.join(exp, 'views.json'), 'utf8'));
check(views.views.every((v) => v.undistorted === true && !v.dist), 'the export serves the photos undistorted (views.json: "undistorted", no "dist")');
// A page of the snippet alone, the model unlit (a flat silhouette), loaded at once.
const snippet = fs.readFileSync(path.join(exp, 'snippet.html'), 'utf8').replace('<texforge-model ', '<texforge-model lighting="unlit" loading="eager" ');
fs.writeFileSync(path.join(exp, 'present.html'), `<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,"></head>
<body style="margin:0"><div style="width:${W}px">${snippet}</div></body></html>`);

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
const blue = [0, 0, 255];
const near = (c, want, tol = 3) => c.every((v, i) => Math.abs(v - want[i]) <= tol);
try {
  const page = await browser.newPage({ viewport: { width: W, height: H }, deviceScaleFactor: 1 });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page: ${e.message}`));
  await page.goto('file://' + path.resolve(exp, 'present.html'));
  await page.waitForFunction(() => { const m = document.querySelector('texforge-model'); return m && (m.frames > 0 || m.state === 'error'); },
    null, { timeout: 30000 });
  const el = (expr) => page.evaluate(`document.querySelector('texforge-model').${expr}`);
  check(await el('state') === 'ready', `file://: the element is ready (${await el('error') || 'no error'})`);
  const setPhoto = (visible) => page.evaluate((v) => {
    document.querySelector('texforge-model').shadowRoot.getElementById('photo').style.visibility = v ? '' : 'hidden';
  }, visible);
  const shot = async () => decodePNG(await page.locator('texforge-model').screenshot());
  const snap = async (k) => {
    await page.evaluate((i) => document.querySelector('texforge-model').snapTo(i), k);
    await page.waitForFunction((i) => {
      const m = document.querySelector('texforge-model');
      return m.snappedView === i && parseFloat(getComputedStyle(m.shadowRoot.getElementById('photo')).opacity) === 1;
    }, k, { timeout: 20000 });
  };
  const rows = [];
  for (let k = 0; k < dcams.images.length; k++) {
    await snap(k);
    const photoShown = await shot();
    await setPhoto(false);
    const model = await shot();
    await setPhoto(true);
    if (shots && k === 1) {
      fs.writeFileSync(path.join(shots, 'embed_present_photo_1.png'), await page.locator('texforge-model').screenshot());
      await setPhoto(false);
      fs.writeFileSync(path.join(shots, 'embed_present_model_1.png'), await page.locator('texforge-model').screenshot());
      await setPhoto(true);
      // The picture for the docs: the raw distorted photo (what the embed showed before) and the
      // photo as shown now, each with the 3D view's silhouette outline in red.
      const fg = (x, y) => { const c = rgbAt(model, x, y); return c[0] + c[1] > 255; };
      const out = Buffer.alloc(2 * W * H * 3);
      const raw = png(path.join(ddir, 'images', dcams.images[k].name));
      for (let y = 0; y < H; y++)
        for (let x = 0; x < W; x++) {
          const edge = fg(x, y) && [[1, 0], [-1, 0], [0, 1], [0, -1]].some(([dx, dy]) =>
            x + dx >= 0 && y + dy >= 0 && x + dx < W && y + dy < H && !fg(x + dx, y + dy));
          for (const [panel, img] of [[0, raw], [1, photoShown]]) {
            const c = edge ? [255, 0, 0] : rgbAt(img, x, y);
            const o = (y * 2 * W + panel * W + x) * 3;
            out[o] = c[0]; out[o + 1] = c[1]; out[o + 2] = c[2];
          }
        }
      fs.writeFileSync(path.join(shots, 'embed_lens.png'), encodePNG(2 * W, H, out));
    }
    rows.push({ shown: silhouetteIoU(model, blue, photoShown, blue), raw: silhouetteIoU(model, blue, rawMasks[k], [0, 0, 0]),
      bgPhoto: rgbAt(photoShown, 2, 2), bgModel: rgbAt(model, 2, 2) });
  }
  console.log(`distortion k1 ${dist[0]} k2 ${dist[1]}: silhouette IoU, 3D vs photo shown: ${rows.map((x) => x.shown.toFixed(4)).join(' ')};` +
    ` 3D vs the raw distorted photo: ${rows.map((x) => x.raw.toFixed(4)).join(' ')}`);
  const minShown = Math.min(...rows.map((x) => x.shown));
  check(minShown >= 0.99, `the snapped 3D view lines up with the photo under lens distortion (min IoU ${minShown.toFixed(4)} >= 0.99)`);
  const meanRaw = rows.reduce((s, x) => s + x.raw, 0) / rows.length;
  check(meanRaw < 0.98, `... while the raw distorted photo would not (mean IoU ${meanRaw.toFixed(4)})`);
  check(rows.every((x) => near(x.bgPhoto, blue) && near(x.bgModel, blue)),
    `one background: photos matted with their masks over the element's (${rows.map((x) => `${x.bgPhoto}/${x.bgModel}`).join(' ')})`);

  // ---- rest by time: drag a little off photo 0, release; it snaps back after the rest time ----
  await snap(0);
  const box = await page.locator('texforge-model').boundingBox();
  const x0 = box.x + box.width / 2, y0 = box.y + box.height / 2;
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  for (let i = 1; i <= 3; i++) await page.mouse.move(x0 + i, y0);  // 3 px: ~3.6 deg (canvas height = 360 deg)
  await page.mouse.up();
  const tUp = await page.evaluate(() => performance.now());
  check(await el('snappedView') === -1, 'a drag leaves the photo');
  const snapped = await page.waitForFunction(() => {
    const m = document.querySelector('texforge-model');
    if (m.snappedView === 0 && !window.__snapAt) window.__snapAt = performance.now();
    return m.snappedView === 0;
  }, null, { timeout: 10000, polling: 'raf' }).then(() => true, () => false);
  const dt = await page.evaluate((t) => (window.__snapAt || NaN) - t, tUp);
  check(snapped && dt >= 250 && dt < 5000, `at rest near photo 0 it snaps back, ${dt.toFixed(0)} ms after the release (>= 250 ms rest, < 5 s)`);
  await page.close();
} catch (e) {
  check(false, 'unexpected: ' + (e && e.stack ? e.stack : e));
} finally {
  await browser.close();
}
check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
process.exit(failures ? 1 : 0);

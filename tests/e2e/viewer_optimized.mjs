// Compressed GLBs in the viewer and the embed (issue 14), headless Chromium:
//   node viewer_optimized.mjs TEXFORGE DIR [--shots OUT]
// DIR: ref.glb (uncompressed), meshopt.glb and draco.glb (texforge optimize, the web preset with
// meshopt / --geometry draco), tt/ (texforge render --frames of ref.glb: cameras.json, images/, masks/).
// 1. `texforge view GLB --photos tt/cameras.json --masks tt/masks`: one background (the photo matted
//    over the viewer's grey, which the viewer keeps as its background); at each photographed camera the 3D view (photo
//    hidden) vs the photo inside its mask (eroded by a pixel), PSNR; each compressed GLB must be
//    within 1 dB of the uncompressed one at every camera (and its render vs the uncompressed
//    render is reported). The Draco GLB fetches the decoder (draco/), the meshopt one does not.
// 2. `texforge view draco.glb --export E --embed` opened from file://: the Draco model shows (the
//    decoder comes through its .js copies); `view --export` (the full page) from file:// says why not.
// 3. No console errors.
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { startView, stopView, stopAllViews } from './lib/view_server.mjs';
import { decodePNG, rgbAt } from './png.mjs';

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
const tt = path.join(dir, 'tt');
const cams = JSON.parse(fs.readFileSync(path.join(tt, 'cameras.json'), 'utf8'));
const W = cams.images[0].width || cams.width, H = cams.images[0].height || cams.height;
const photoOf = (i) => png(path.join(tt, cams.images[i].image));
const maskOf = (i) => png(path.join(tt, 'masks', path.basename(cams.images[i].image).replace(/\.[^.]+$/, '.png')));

const startServer = (glb) => startView(texforge, [glb, '--photos', path.join(tt, 'cameras.json'), '--masks', path.join(tt, 'masks')]);
const stopServer = stopView;

// PSNR over RGB of a vs b inside `mask` eroded by one pixel (mask null: every pixel).
function psnr(a, b, mask) {
  const inside = (x, y) => !mask || (x >= 0 && y >= 0 && x < W && y < H && rgbAt(mask, x, y)[0] >= 128);
  let se = 0, n = 0;
  for (let y = 0; y < H; y++)
    for (let x = 0; x < W; x++) {
      if (!(inside(x, y) && inside(x - 1, y) && inside(x + 1, y) && inside(x, y - 1) && inside(x, y + 1))) continue;
      const p = rgbAt(a, x, y), q = rgbAt(b, x, y);
      for (let c = 0; c < 3; c++) se += (p[c] - q[c]) ** 2;
      n += 3;
    }
  return se === 0 ? Infinity : 10 * Math.log10((255 * 255 * n) / se);
}
const objectFraction = (img, bg) => {
  let k = 0, t = 0;
  for (let y = 0; y < img.height; y += 2)
    for (let x = 0; x < img.width; x += 2) {
      const c = rgbAt(img, x, y);
      if (Math.abs(c[0] - bg[0]) + Math.abs(c[1] - bg[1]) + Math.abs(c[2] - bg[2]) > 30) k++;
      t++;
    }
  return k / t;
};

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
const watch = (page, tag) => {
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`${tag} console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`${tag} page: ${e.message}`));
};

// The 3D view at each photographed camera (photo hidden), the requests the page made.
async function viewerShots(glb) {
  const s = await startServer(path.join(dir, glb));
  const page = await browser.newPage({ viewport: { width: W, height: H }, deviceScaleFactor: 1 });
  watch(page, glb);
  const requests = [];
  page.on('request', (r) => requests.push(new URL(r.url()).pathname));
  const t1 = Date.now();
  await page.goto(`${s.url}?ui=minimal`);
  await page.waitForFunction(() => window.__viewer && (window.__viewer.ready || window.__viewer.state === 'error'), null, { timeout: 60000 });
  const error = await page.evaluate(() => window.__viewer.error);
  console.log(`  ${glb}: page ready in ${Date.now() - t1} ms`);
  await page.evaluate(() => { for (const id of ['panel', 'status']) document.getElementById(id).style.visibility = 'hidden'; });
  const out = [];
  let background = null;
  if (!error) {
    for (let k = 0; k < cams.images.length; k++) {
      await page.evaluate((i) => window.__viewer.snapTo(i), k);
      await page.waitForFunction((i) => window.__viewer.state === 'photo' && window.__viewer.snappedView === i, k, { timeout: 30000 });
      if (k === 0) {  // one background: the photo (matted with its mask) and the 3D view's
        await page.waitForFunction(() => window.__viewer.photoOpacity === 1, null, { timeout: 10000 });
        background = { photo: rgbAt(decodePNG(await page.screenshot()), 1, 1), viewer: await page.evaluate(() => window.__viewer.background) };
      }
      await page.evaluate(() => window.__viewer.peekModel(true));
      const f = await page.evaluate(() => window.__viewer.frames);
      await page.waitForFunction((n) => window.__viewer.frames > n + 2, f);
      const buf = await page.screenshot();
      if (shots && k === 1) fs.writeFileSync(path.join(shots, `optimized_${glb.replace('.glb', '')}_${k}.png`), buf);
      out.push(decodePNG(buf));
      await page.evaluate(() => window.__viewer.peekModel(false));
    }
  }
  await page.close();
  await stopServer(s);
  return { shots: out, error, requests, background };
}

try {
  // ---- 1. the viewer: uncompressed, meshopt, Draco at the photographed cameras ----
  const ref = await viewerShots('ref.glb');
  check(!ref.error && ref.shots.length === cams.images.length, `ref.glb shows (${ref.error || 'no error'})`);
  const refPsnr = ref.shots.map((img, k) => psnr(img, photoOf(k), maskOf(k)));
  const bgOk = ref.background && ref.background.viewer.every((c, i) => Math.abs(c - 232) <= 2 && Math.abs(ref.background.photo[i] - c) <= 3);
  check(bgOk, `--masks: one background, the photo matted over the viewer's grey (photo ${ref.background && ref.background.photo}, 3D ${ref.background && ref.background.viewer}; the photos' own is black)`);
  console.log(`ref.glb      ${fs.statSync(path.join(dir, 'ref.glb')).size} bytes  PSNR vs photo per camera ${refPsnr.map((p) => p.toFixed(2)).join(' ')}`);
  for (const glb of ['meshopt.glb', 'draco.glb']) {
    const r = await viewerShots(glb);
    check(!r.error && r.shots.length === cams.images.length, `${glb} shows in the viewer (${r.error || 'no error'})`);
    if (r.error) continue;
    const p = r.shots.map((img, k) => psnr(img, photoOf(k), maskOf(k)));
    const vsRef = r.shots.map((img, k) => psnr(img, ref.shots[k], null));
    const worst = Math.max(...p.map((x, k) => refPsnr[k] - x));
    console.log(`${glb.padEnd(12)} ${fs.statSync(path.join(dir, glb)).size} bytes  PSNR vs photo per camera ${p.map((x) => x.toFixed(2)).join(' ')}` +
      `  (vs the uncompressed render: ${vsRef.map((x) => x.toFixed(2)).join(' ')} dB)`);
    check(worst <= 1, `${glb}: within 1 dB of the uncompressed GLB at every photographed camera (worst ${worst.toFixed(2)} dB lower)`);
    const draco = r.requests.some((q) => q.endsWith('/draco/draco_decoder.wasm'));
    check(glb === 'draco.glb' ? draco : !draco, `${glb}: ${draco ? 'fetched' : 'did not fetch'} the Draco decoder`);
  }

  // ---- 2. from file://: the embed with a Draco GLB; the full page says why it cannot ----
  const embedDir = path.join(dir, 'embed_draco');
  const fpage = await browser.newPage({ viewport: { width: 1000, height: 700 }, deviceScaleFactor: 1 });
  watch(fpage, 'file embed');
  await fpage.goto('file://' + path.resolve(embedDir, 'index.html'));
  await fpage.waitForFunction(() => {
    const m = document.querySelector('texforge-model');
    return m && (m.frames > 0 || m.state === 'error');
  }, null, { timeout: 30000 });
  await fpage.waitForTimeout(400);  // the poster fades out
  const state = await fpage.evaluate(() => document.querySelector('texforge-model').state);
  const ferr = await fpage.evaluate(() => document.querySelector('texforge-model').error);
  const bg = await fpage.evaluate(() => getComputedStyle(document.querySelector('texforge-model')).backgroundColor.match(/\d+/g).map(Number));
  const shot = decodePNG(await fpage.locator('texforge-model').screenshot());
  if (shots) fs.writeFileSync(path.join(shots, 'optimized_embed_draco_file.png'), await fpage.locator('texforge-model').screenshot());
  check(state === 'ready' && objectFraction(shot, bg) > 0.05,
    `file://: the embed shows the Draco GLB (${state}${ferr ? ': ' + ferr : ''}; ${(100 * objectFraction(shot, bg)).toFixed(1)}% object pixels)`);
  await fpage.close();
  const vpage = await browser.newPage({ viewport: { width: 640, height: 480 } });
  await vpage.goto('file://' + path.resolve(dir, 'view_draco', 'index.html'));
  await vpage.waitForFunction(() => document.body.dataset.state === 'error', null, { timeout: 10000 }).catch(() => {});
  const why = await vpage.evaluate(() => document.getElementById('status').textContent);
  check(/file:\/\//.test(why) && /web server/.test(why) && /--embed/.test(why), `file://: view --export's page says why not: "${why.slice(0, 80)}..."`);
  await vpage.close();
} catch (e) {
  check(false, 'unexpected: ' + (e && e.stack ? e.stack : e));
} finally {
  await browser.close();
  stopAllViews();
}
check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
process.exit(failures ? 1 : 0);

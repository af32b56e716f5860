// Browser test of `texforge view --export DIR --embed` (<texforge-model>, web/src/embed.js) in
// headless Chromium (playwright-core + Debian's chromium).
//   node embed_browser.mjs EXPORT_DIR OUT_DIR
// The export's files are served to the page by request interception (no server: the test holds
// model.glb back to see the poster and the progress bar, and counts requests for lazy loading).
// Checks: on a plain page, below the fold, nothing loads until it is scrolled into view; then the
// poster shows first (screenshot = poster.png) with the progress bar; the model replaces it
// (object pixels, close to the poster rendered from the same camera); alt text and role; Tab
// focuses it with a visible focus ring; arrows and + change the view; presentation mode shows a
// photo; auto-rotate turns it; no console errors. From file://: the demo page shows the model; without model.glb.js
// it says why in the page.
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { decodePNG, rgbAt } from './png.mjs';

const [dir, out] = process.argv.slice(2);
fs.mkdirSync(out, { recursive: true });
let failures = 0;
const T0 = Date.now();
const check = (ok, what) => {
  what = `[${((Date.now() - T0) / 1000).toFixed(1)}s] ${what}`;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
};
const poster = decodePNG(fs.readFileSync(path.join(dir, 'poster.png')));
const snippet = fs.readFileSync(path.join(dir, 'snippet.html'), 'utf8');
const W = poster.width, H = poster.height;  // the element is sized to the poster (800x600 unless --embed-size)
const types = { html: 'text/html', js: 'text/javascript', glb: 'model/gltf-binary', json: 'application/json', png: 'image/png' };

// Mean absolute difference (0-255) between two same-size images, every 2nd pixel.
function meanDiff(a, b) {
  let s = 0, n = 0;
  for (let y = 0; y < Math.min(a.height, b.height); y += 2)
    for (let x = 0; x < Math.min(a.width, b.width); x += 2) {
      const p = rgbAt(a, x, y), q = rgbAt(b, x, y);
      s += (Math.abs(p[0] - q[0]) + Math.abs(p[1] - q[1]) + Math.abs(p[2] - q[2])) / 3;
      n++;
    }
  return s / n;
}
const objectFraction = (img) => {
  let n = 0, t = 0;
  for (let y = 0; y < img.height; y += 2)
    for (let x = 0; x < img.width; x += 2) {
      const c = rgbAt(img, x, y);
      if (c[0] + c[1] + c[2] < 3 * 255 - 30) n++;
      t++;
    }
  return n / t;
};

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
    '--allow-file-access-from-files=false'],
});
const errors = [];
function watch(page, tag) {
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`${tag} console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`${tag} page: ${e.message}`));
}
const shotOf = async (page) => decodePNG(await page.locator('texforge-model').screenshot());
const el = (page, expr) => page.evaluate(`document.querySelector('texforge-model').${expr}`);
// A key press renders a few frames (the element draws only while something moves).
async function frames(page, more = 1) {
  const f = await el(page, 'frames');
  await page.waitForFunction((n) => document.querySelector('texforge-model').frames > n, f + more, { timeout: 3000 }).catch(() => {});
}

try {
  // ---- 1. the snippet on a plain page, served over http ----
  const page = await browser.newPage({ viewport: { width: W + 40, height: H + 40 }, deviceScaleFactor: 1 });
  watch(page, 'http');
  const requested = [];
  let release;
  const held = new Promise((r) => { release = r; });
  await page.route('http://shop.test/**', async (route) => {
    const url = new URL(route.request().url());
    const name = url.pathname.slice(1);
    requested.push(name);
    if (name === 'product.html') {
      const body = `<!doctype html><html><head><meta charset="utf-8"><link rel="icon" href="data:,"></head>
        <body style="margin:20px"><div id="above" style="height:${H + 400}px">A shop page: the model is further down.</div>
        <div style="width:${W}px">${snippet}</div></body></html>`;
      return route.fulfill({ status: 200, contentType: 'text/html', body });
    }
    const file = path.join(dir, name);
    if (!fs.existsSync(file)) return route.fulfill({ status: 404, body: 'not found' });
    if (name === 'model.glb') await held;
    return route.fulfill({ status: 200, contentType: types[path.extname(name).slice(1)] || 'application/octet-stream',
      body: fs.readFileSync(file) });
  });
  await page.goto('http://shop.test/product.html');
  await page.waitForFunction(() => customElements.get('texforge-model'));
  await page.waitForTimeout(400);
  check(!requested.includes('model.glb') && await el(page, 'state') === 'idle',
    `lazy: below the fold nothing loads (state ${await el(page, 'state')}, requests: ${requested.join(' ')})`);
  check(await el(page, 'getAttribute("aria-label")') === await el(page, 'getAttribute("alt")') &&
    await el(page, 'getAttribute("role")') === 'img', 'alt text is the aria-label, role img');

  await page.locator('texforge-model').scrollIntoViewIfNeeded();
  await page.waitForFunction(() => document.querySelector('texforge-model').state === 'loading', null, { timeout: 5000 });
  // The route handler records the request a moment after the element says 'loading' (a loaded
  // machine widens that gap): poll for it, up to 5 s.
  for (let i = 0; i < 50 && !requested.includes('model.glb'); i++) await page.waitForTimeout(100);
  check(requested.includes('model.glb'), 'scrolled into view: model.glb is requested');
  const progressShown = await page.evaluate(() => {
    const p = document.querySelector('texforge-model').shadowRoot.getElementById('progress');
    const r = p.getBoundingClientRect();
    return !p.hidden && r.width > 50 && r.height > 0;
  });
  check(progressShown, 'the progress bar shows while the model loads');
  const early = await shotOf(page);
  fs.writeFileSync(path.join(out, 'embed_1_poster.png'), await page.locator('texforge-model').screenshot());
  const dPoster = meanDiff(early, poster);
  check(dPoster < 6, `the poster shows first (screenshot vs poster.png: mean difference ${dPoster.toFixed(1)} / 255)`);

  release();
  await page.waitForFunction(() => document.querySelector('texforge-model').frames > 0, null, { timeout: 20000 });
  await page.waitForTimeout(500);  // the poster fades out (0.3 s)
  const loaded = await shotOf(page);
  fs.writeFileSync(path.join(out, 'embed_2_model.png'), await page.locator('texforge-model').screenshot());
  check(await el(page, 'state') === 'ready', `state ready (${await el(page, 'error') || 'no error'})`);
  const posterOpacity = await page.evaluate(() =>
    parseFloat(getComputedStyle(document.querySelector('texforge-model').shadowRoot.getElementById('poster-layer')).opacity));
  check(posterOpacity === 0, `the poster is gone once the model draws (opacity ${posterOpacity})`);
  const frac = objectFraction(loaded);
  check(frac > 0.05 && frac < 0.9, `the model is drawn (${(100 * frac).toFixed(1)}% object pixels)`);
  const dModel = meanDiff(loaded, poster);
  check(dModel < 10, `the first 3D frame matches the poster rendered from the same camera (mean difference ${dModel.toFixed(1)} / 255)`);

  // Keyboard: Tab reaches it (the only focusable thing), with a visible focus ring; keys move the view.
  await page.keyboard.press('Tab');
  const focus = await page.evaluate(() => {
    const m = document.querySelector('texforge-model');
    const s = getComputedStyle(m);
    return { active: document.activeElement === m, outline: s.outlineStyle, width: parseFloat(s.outlineWidth) };
  });
  check(focus.active && focus.outline !== 'none' && focus.width >= 2, `Tab focuses the model with a focus ring (${JSON.stringify(focus)})`);
  const o0 = await el(page, 'cameraOrbit');
  await page.keyboard.press('ArrowLeft');
  await page.keyboard.press('ArrowLeft');
  await frames(page);
  const o1 = await el(page, 'cameraOrbit');
  const turned = await shotOf(page);
  const dTurn = Math.abs(((o1.az - o0.az + 540) % 360) - 180);
  check(dTurn > 20 && dTurn < 40, `ArrowLeft x2 turns the model (azimuth ${o0.az.toFixed(1)} -> ${o1.az.toFixed(1)})`);
  check(meanDiff(turned, loaded) > 1, `... and the picture changes (mean difference ${meanDiff(turned, loaded).toFixed(1)})`);
  await page.keyboard.press('+');
  await frames(page);
  const o2 = await el(page, 'cameraOrbit');
  check(o2.dist < o1.dist * 0.9, `+ zooms in (distance ${o1.dist.toFixed(2)} -> ${o2.dist.toFixed(2)})`);
  await page.keyboard.press('Home');
  await frames(page);
  const o3 = await el(page, 'cameraOrbit');
  check(Math.abs(o3.az - o0.az) < 0.5 && Math.abs(o3.dist - o0.dist) < 0.01, 'Home goes back to camera-orbit');

  // Presentation mode: snapping to view 1 shows its photo.
  if (snippet.includes('presentation=')) {
    await page.evaluate(() => document.querySelector('texforge-model').snapTo(1));
    await page.waitForFunction(() => document.querySelector('texforge-model').snappedView === 1, null, { timeout: 5000 })
      .catch(() => {});
    await page.waitForTimeout(400);
    const photoShown = await page.evaluate(() =>
      parseFloat(getComputedStyle(document.querySelector('texforge-model').shadowRoot.getElementById('photo')).opacity));
    check(await el(page, 'snappedView') === 1 && photoShown > 0.9, `presentation: snapTo(1) shows photo 1 (opacity ${photoShown})`);
    const buf = await page.locator('texforge-model').screenshot();
    fs.writeFileSync(path.join(out, 'embed_3_photo.png'), buf);
    // The screenshot is the photo, fitted whole (object-fit: contain; here the same aspect).
    const shotImg = decodePNG(buf), photo = decodePNG(fs.readFileSync(path.join(dir, 'photos', '001.png')));
    const sc = Math.min(shotImg.width / photo.width, shotImg.height / photo.height);
    const ox = (shotImg.width - photo.width * sc) / 2, oy = (shotImg.height - photo.height * sc) / 2;
    let sum = 0, n = 0;
    for (let py = 3; py < photo.height - 3; py += 3)
      for (let px = 3; px < photo.width - 3; px += 3) {
        const a = rgbAt(shotImg, Math.round(ox + (px + 0.5) * sc - 0.5), Math.round(oy + (py + 0.5) * sc - 0.5)), b = rgbAt(photo, px, py);
        sum += (Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2])) / 3;
        n++;
      }
    check(sum / n < 6, `... the element shows photos/001.png (mean difference ${(sum / n).toFixed(1)} / 255)`);
  }
  await page.close();

  // ---- 2. the demo page from file:// ----
  const fpage = await browser.newPage({ viewport: { width: 1000, height: 700 }, deviceScaleFactor: 1 });
  watch(fpage, 'file');
  await fpage.goto('file://' + path.resolve(dir, 'index.html'));
  await fpage.waitForFunction(() => {
    const m = document.querySelector('texforge-model');
    return m && (m.frames > 0 || m.state === 'error');
  }, null, { timeout: 20000 });
  const ftimes = await fpage.evaluate(() => ({ nav: performance.now() }));
  await fpage.waitForTimeout(400);
  check(await el(fpage, 'state') === 'ready', `file:// demo page loads the model (${await el(fpage, 'error') || 'no error'}; ${ftimes.nav.toFixed(0)} ms)`);
  const fshot = await shotOf(fpage);
  fs.writeFileSync(path.join(out, 'embed_4_file.png'), await fpage.screenshot());
  check(objectFraction(fshot) > 0.05, `file://: the model is drawn (${(100 * objectFraction(fshot)).toFixed(1)}% object pixels)`);
  // auto-rotate (set here: the export has none) turns the model until it is touched.
  const a0 = await el(fpage, 'cameraOrbit');
  await fpage.evaluate(() => document.querySelector('texforge-model').setAttribute('auto-rotate', '90'));
  await fpage.waitForTimeout(700);
  const a1 = await el(fpage, 'cameraOrbit');
  const turn = Math.abs(((a1.az - a0.az + 540) % 360) - 180);
  check(turn > 12, `auto-rotate (90 deg/s) turns the model in 0.7 s (azimuth ${a0.az.toFixed(1)} -> ${a1.az.toFixed(1)})`);
  await fpage.close();

  // Without model.glb.js, from file:// the element says why in the page (no console error: a warning).
  const bare = path.join(out, 'bare');
  fs.rmSync(bare, { recursive: true, force: true });
  fs.cpSync(dir, bare, { recursive: true });
  fs.rmSync(path.join(bare, 'model.glb.js'));
  const bpage = await browser.newPage({ viewport: { width: 1000, height: 700 }, deviceScaleFactor: 1 });
  await bpage.goto('file://' + path.resolve(bare, 'index.html'));
  await bpage.waitForFunction(() => document.querySelector('texforge-model').state === 'error', null, { timeout: 20000 }).catch(() => {});
  const msg = await bpage.evaluate(() => {
    const m = document.querySelector('texforge-model').shadowRoot.getElementById('message');
    return { text: m.textContent, visible: m.getBoundingClientRect().height > 0 };
  });
  check(msg.visible && /file:\/\//.test(msg.text) && /web server/.test(msg.text), `file:// without model.glb.js says why: "${msg.text.slice(0, 90)}..."`);
  await bpage.close();

  check(errors.length === 0, `no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
} catch (e) {
  check(false, 'unexpected: ' + (e && e.stack ? e.stack : e));
} finally {
  await browser.close();
}
console.log(failures ? `${failures} check(s) failed` : 'all embed browser checks passed');
process.exit(failures ? 1 : 0);

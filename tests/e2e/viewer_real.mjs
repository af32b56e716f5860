// The viewer on real calibrated photos: for every photographed view, snap to its camera
// (__viewer.snapTo), hide the photo (peekModel) and compare the model's silhouette in the canvas
// with the photo's (pixels brighter than a threshold: the dark-background datasets). Prints the
// IoU per view and fails when the mean is below MIN_IOU or the page logs an error.
//   node viewer_real.mjs TEXFORGE MODEL.glb CAMERAS [MIN_IOU] [THRESHOLD]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { chromium } from 'playwright-core';
import { decodePNG, rgbAt } from './png.mjs';

const [texforge, model, cameras, minArg, thrArg] = process.argv.slice(2);
const minIoU = parseFloat(minArg || '0.9'), threshold = parseFloat(thrArg || '35');
const child = spawn(texforge, ['view', model, '--photos', cameras, '--no-browser'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  const timer = setTimeout(() => reject(new Error('texforge view printed no URL')), 30000);
  child.stdout.on('data', (d) => { const m = String(d).match(/http:\/\/\S+/); if (m) { clearTimeout(timer); resolve(m[0]); } });
});
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const errors = [];
let ok = true;
try {
  const views = JSON.parse(await (await fetch(url + 'views.json')).text()).views;
  const W = views[0].width, H = views[0].height;  // the canvas = the photo size: no letterboxing
  const page = await browser.newPage({ viewport: { width: W, height: H }, deviceScaleFactor: 1 });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(url + '?lighting=flat');
  await page.waitForFunction(() => window.__viewer.ready, null, { timeout: 60000 });
  await page.selectOption('#mode', 'texture');
  // The 3D view's background: the photos' backdrop colour when uniform (one background), else grey.
  const bg = await page.evaluate(() => window.__viewer.background || [232, 232, 232]);
  await page.evaluate(() => { for (const id of ['panel', 'status']) document.getElementById(id).style.visibility = 'hidden'; });
  const photoDir = path.dirname(cameras);
  const ious = [];
  for (let i = 0; i < views.length; i++) {
    await page.evaluate((k) => window.__viewer.snapTo(k), i);
    await page.waitForFunction((k) => window.__viewer.state === 'photo' && window.__viewer.snappedView === k, i, { timeout: 20000 });
    await page.evaluate(() => window.__viewer.peekModel(true));
    const f = await page.evaluate(() => window.__viewer.frames);
    await page.waitForFunction((n) => window.__viewer.frames > n + 3, f);
    const img = decodePNG(await page.screenshot());
    await page.evaluate(() => window.__viewer.peekModel(false));
    const file = [path.join(photoDir, views[i].name), path.join(photoDir, 'images', views[i].name)].find((p) => fs.existsSync(p));
    const photo = decodePNG(fs.readFileSync(file));
    let inter = 0, uni = 0;
    for (let y = 0; y < H; y++)
      for (let x = 0; x < W; x++) {
        const c = rgbAt(img, x, y), p = rgbAt(photo, x, y);
        const a = Math.abs(c[0] - bg[0]) + Math.abs(c[1] - bg[1]) + Math.abs(c[2] - bg[2]) > 12;
        const b = (p[0] + p[1] + p[2]) / 3 > threshold;
        if (a && b) inter++;
        if (a || b) uni++;
      }
    ious.push(uni ? inter / uni : 0);
  }
  const mean = ious.reduce((a, b) => a + b, 0) / ious.length;
  console.log(`silhouette IoU per view (viewer's model at each photo's camera vs the photo): ${ious.map((x) => x.toFixed(3)).join(' ')}`);
  console.log(`${mean >= minIoU ? 'ok  ' : 'FAIL'} mean IoU ${mean.toFixed(3)} over ${ious.length} views (goal >= ${minIoU})`);
  ok = mean >= minIoU;
} finally {
  await browser.close();
  child.kill('SIGINT');
}
console.log(`${errors.length ? 'FAIL' : 'ok  '} no console errors${errors.length ? ': ' + errors.join(' | ') : ''}`);
process.exit(ok && !errors.length ? 0 : 1);

// A screenshot of a model in `texforge view` (real headless Chromium), for the docs:
//   node bench/weather/viewer_shot.mjs TEXFORGE MODEL.glb OUT.png [LIGHTING] [AZIMUTH]
// AZIMUTH (degrees around up from the glTF front +Z towards +X; default: the viewer's home view)
// is reached by dragging the canvas as a user would.
// Run from the source root (its node_modules has playwright-core). Fails on console errors.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { chromium } from 'playwright-core';

const [texforge, model, out, lighting = 'dramatic', azimuth] = process.argv.slice(2);
const server = spawn(texforge, ['view', model, '--no-browser'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let text = '';
  const timer = setTimeout(() => reject(new Error('no URL from texforge view')), 20000);
  server.stdout.on('data', (d) => {
    text += d;
    const m = text.match(/(http:\/\/[^\s]+)/);
    if (m) { clearTimeout(timer); resolve(m[1]); }
  });
});
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--no-first-run'],
});
const errors = [];
try {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.__viewer && window.__viewer.frames > 5, null, { timeout: 30000 });
  await page.selectOption('#lighting', lighting);
  if (azimuth !== undefined) {
    const settle = async () => {
      const n = await page.evaluate(() => window.__viewer.frames);
      await page.waitForFunction((k) => window.__viewer.frames > k + 30, n);
    };
    const drag = async (dx) => {
      await page.mouse.move(400, 300);
      await page.mouse.down();
      for (let i = 1; i <= 10; ++i) await page.mouse.move(400 + (dx * i) / 10, 300);
      await page.mouse.up();
      await settle();
    };
    const wrap = (a) => ((((a + 180) % 360) + 360) % 360) - 180;
    let az = await page.evaluate(() => window.__viewer.azimuth);
    await drag(40);  // calibrates degrees per pixel (damping included)
    const az1 = await page.evaluate(() => window.__viewer.azimuth);
    const perPx = wrap(az1 - az) / 40;
    az = az1;
    for (let k = 0; k < 6 && Math.abs(wrap(Number(azimuth) - az)) > 2; ++k) {
      await drag(Math.max(-300, Math.min(300, wrap(Number(azimuth) - az) / perPx)));
      az = await page.evaluate(() => window.__viewer.azimuth);
    }
    console.log('azimuth ' + az.toFixed(1));
  }
  const f = await page.evaluate(() => window.__viewer.frames);
  await page.waitForFunction((n) => window.__viewer.frames > n + 5, f);
  fs.writeFileSync(out, await page.screenshot());
} finally {
  await browser.close();
  server.kill('SIGINT');
}
if (errors.length) { console.error('console errors: ' + errors.join(' | ')); process.exit(1); }
console.log('wrote ' + out);

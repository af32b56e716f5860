// A screenshot of a model in `texforge view` (real headless Chromium), for the docs:
//   node bench/weather/viewer_shot.mjs TEXFORGE MODEL.glb OUT.png [LIGHTING]
// Run from the source root (its node_modules has playwright-core). Fails on console errors.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { chromium } from 'playwright-core';

const [texforge, model, out, lighting = 'dramatic'] = process.argv.slice(2);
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
  const f = await page.evaluate(() => window.__viewer.frames);
  await page.waitForFunction((n) => window.__viewer.frames > n + 5, f);
  fs.writeFileSync(out, await page.screenshot());
} finally {
  await browser.close();
  server.kill('SIGINT');
}
if (errors.length) { console.error('console errors: ' + errors.join(' | ')); process.exit(1); }
console.log('wrote ' + out);

// The README's picture of the embed demo page: opens DIR/index.html (written by
// `texforge view MODEL --export DIR --embed`) from file:// in headless Chromium and saves a screenshot.
//   node bench/embed_shot.mjs DIR OUT.png [WIDTHxHEIGHT]
import path from 'node:path';
import { chromium } from 'playwright-core';

const [dir, out, size = '1000x560'] = process.argv.slice(2);
const [width, height] = size.split('x').map(Number);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const page = await browser.newPage({ viewport: { width, height }, deviceScaleFactor: 1 });
await page.goto('file://' + path.resolve(dir, 'index.html'));
await page.waitForFunction(() => { const m = document.querySelector('texforge-model'); return m && (m.frames > 0 || m.state === 'error'); },
  null, { timeout: 60000 });
await page.keyboard.press('Tab');  // show the focus ring, as a keyboard user sees it
await page.waitForTimeout(600);
await page.screenshot({ path: out });
console.log(`wrote ${out} (${await page.evaluate(() => document.querySelector('texforge-model').state)})`);
await browser.close();

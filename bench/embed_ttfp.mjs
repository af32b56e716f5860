// Time to first picture of an exported viewer page on a throttled connection (Chromium devtools
// network throttling through CDP Network.emulateNetworkConditions), by hand, not CI.
//   node bench/embed_ttfp.mjs NAME=DIR [NAME=DIR ...] [--mbit 10] [--latency-ms 40] [--runs 3]
// Each DIR is served by a small static server in this script (Content-Length, no compression:
// what a plain static host sends) with the browser cache off. Per page it reports, median over the
// runs, in ms from navigation start:
//   first picture: the first thing of the product on screen: for `texforge view --export`'s page
//                  (window.__viewer) its first rendered frame (it draws nothing before the model
//                  arrived); for an --embed page (<texforge-model>) the poster <img> painted;
//   3D ready:      the first 3D frame (both);
// the bytes the page fetched until then, and from resource timing when the files the first picture
// needs had arrived and when model.glb had (network alone: a busy CPU moves these less).
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { chromium } from 'playwright-core';

const args = process.argv.slice(2);
const opt = (name, d) => { const i = args.indexOf(name); return i >= 0 ? Number(args.splice(i, 2)[1]) : d; };
const mbit = opt('--mbit', 10), latency = opt('--latency-ms', 40), runs = opt('--runs', 3);
const sites = args.map((a) => { const [name, dir] = a.split('='); return { name, dir: path.resolve(dir) }; });
const types = { html: 'text/html', js: 'text/javascript', glb: 'model/gltf-binary', json: 'application/json', png: 'image/png',
  jpg: 'image/jpeg', webp: 'image/webp' };

function serve(dir) {
  const server = http.createServer((req, res) => {
    let p = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    if (p.endsWith('/')) p += 'index.html';
    const file = path.join(dir, path.normalize(p));
    if (!file.startsWith(dir) || !fs.existsSync(file) || !fs.statSync(file).isFile()) { res.writeHead(404); res.end(); return; }
    const body = fs.readFileSync(file);
    res.writeHead(200, { 'Content-Type': types[path.extname(file).slice(1)] || 'application/octet-stream',
      'Content-Length': body.length, 'Cache-Control': 'no-store' });
    res.end(body);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

// Polls every animation frame from the first script on; records when each milestone is first seen.
const probe = () => {
  window.__ttfp = {};
  const mark = (k) => { if (!(k in window.__ttfp)) window.__ttfp[k] = performance.now(); };
  const tick = () => {
    const v = window.__viewer;
    if (v && v.frames > 0) { mark('first'); mark('ready'); }
    const el = document.querySelector('texforge-model');
    if (el) {
      const img = el.querySelector('img[slot=poster]');
      if (img && img.complete && img.naturalWidth > 0) mark('first');
      if (el.frames > 0) { mark('first'); mark('ready'); }
    }
    if (!('ready' in window.__ttfp)) requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
};

const median = (a) => { const s = [...a].sort((x, y) => x - y); return s[Math.floor(s.length / 2)]; };
// A fresh browser per run (nothing cached, and one crash does not end the bench).
const launch = () => chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
console.log(`throttled: ${mbit} Mbit/s down, ${latency} ms latency; ${runs} runs, median`);
console.log('| page | files | first picture (ms) | 3D ready (ms) | bytes until 3D ready | network: first-picture files in (ms) | network: model.glb in (ms) |');
console.log('|---|---|---:|---:|---:|---:|---:|');
for (const site of sites) {
  const server = await serve(site.dir);
  const url = `http://127.0.0.1:${server.address().port}/`;
  const first = [], ready = [], bytes = [], netFirst = [], netModel = [];
  for (let r = 0; r < runs; r++) {
    const browser = await launch();
    const context = await browser.newContext({ viewport: { width: 1000, height: 700 }, deviceScaleFactor: 1 });
    const page = await context.newPage();
    await page.addInitScript(probe);
    const cdp = await context.newCDPSession(page);
    await cdp.send('Network.enable');
    await cdp.send('Network.setCacheDisabled', { cacheDisabled: true });
    await cdp.send('Network.emulateNetworkConditions', {
      offline: false, latency, downloadThroughput: (mbit * 1e6) / 8, uploadThroughput: (mbit * 1e6) / 8 });
    await page.goto(url);
    await page.waitForFunction(() => window.__ttfp && 'ready' in window.__ttfp, null, { timeout: 120000 });
    const t = await page.evaluate(() => window.__ttfp);
    // Bytes fetched until 3D ready: the resources that had finished by then (same origin: transferSize is known).
    const got = await page.evaluate((ready) => performance.getEntriesByType('navigation').concat(performance.getEntriesByType('resource'))
      .filter((e) => e.responseEnd <= ready).reduce((s, e) => s + (e.transferSize || e.encodedBodySize || 0), 0), t.ready);
    // Network only (less sensitive to a busy CPU): when the files the first picture needs had
    // arrived (the page, plus viewer.js + model.glb for view --export's page, poster.png for
    // --embed), and when model.glb had.
    const net = await page.evaluate(() => {
      const end = (re) => Math.max(0, ...performance.getEntriesByType('resource').filter((e) => re.test(e.name)).map((e) => e.responseEnd));
      const nav = performance.getEntriesByType('navigation')[0].responseEnd;
      const embed = !!document.querySelector('texforge-model');
      return { first: Math.max(nav, embed ? end(/poster\.png$/) : Math.max(end(/viewer\.js$/), end(/model\.glb$/))), model: end(/model\.glb$/) };
    });
    netFirst.push(net.first), netModel.push(net.model);
    first.push(t.first), ready.push(t.ready), bytes.push(got);
    await browser.close();
  }
  const files = fs.readdirSync(site.dir).filter((f) => !f.endsWith('.js') || f === 'viewer.js' || f === 'texforge-embed.js').join(' ');
  console.log(`| ${site.name} | ${files} | ${median(first).toFixed(0)} | ${median(ready).toFixed(0)} | ${median(bytes)} | ${median(netFirst).toFixed(0)} | ${median(netModel).toFixed(0)} |`);
  server.close();
}

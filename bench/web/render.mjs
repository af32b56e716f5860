// node bench/web/render.mjs BUNDLE.js DIR REF.glb A.glb B.glb ... -> JSON {file: {psnr_mean, ...}}
// Serves DIR over HTTP, opens a page with the bundle in headless Chromium (playwright-core).
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const { chromium } = require('playwright-core');
const [bundle, dir, ref, ...others] = process.argv.slice(2);
const server = http.createServer((req, res) => {
  const u = decodeURIComponent(new URL(req.url, 'http://x').pathname);
  if (u === '/favicon.ico') { res.statusCode = 204; res.end(); return; }
  if (u === '/') { res.setHeader('Content-Type', 'text/html'); res.end('<!doctype html><body style="margin:0"><script src="/bundle.js"></script></body>'); return; }
  const f = u === '/bundle.js' ? bundle : path.join(dir, path.basename(u));
  fs.readFile(f, (err, data) => {
    if (err) { res.statusCode = 404; res.end(); return; }
    res.setHeader('Content-Type', f.endsWith('.js') ? 'text/javascript' : 'model/gltf-binary');
    res.end(data);
  });
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const port = server.address().port;
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true, args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'] });
const page = await browser.newPage();
const errors = [];
page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
page.on('pageerror', (e) => errors.push(String(e)));
await page.goto(`http://127.0.0.1:${port}/`);
await page.waitForFunction(() => window.ready === true, null, { timeout: 60000 });
const result = await page.evaluate(([r, o]) => window.run(r, o), ['/' + path.basename(ref), others.map((f) => '/' + path.basename(f))]);
const named = {};
for (const [k, v] of Object.entries(result)) named[k.slice(1)] = v;
if (errors.length) named._console_errors = errors;
console.log(JSON.stringify(named, null, 1));
await browser.close();
server.close();

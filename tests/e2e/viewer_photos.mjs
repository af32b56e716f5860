// Stand-in photographed views for the browser test when `texforge render` is not available: a
// ring of N cameras around the OBJ's bounding-box centre (texforge JSON cameras, +Y up) and one
// synthetic PNG per camera (a colour pattern unique to the view, not a rendering of the model).
//   node viewer_photos.mjs MODEL.obj OUTDIR N
import fs from 'node:fs';
import path from 'node:path';
import { encodePNG } from './png.mjs';

const [obj, out, nArg] = process.argv.slice(2);
const n = parseInt(nArg || '8', 10);
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const line of fs.readFileSync(obj, 'utf8').split('\n')) {
  if (!line.startsWith('v ')) continue;
  const p = line.trim().split(/\s+/).slice(1, 4).map(Number);
  for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
}
const center = lo.map((l, k) => (l + hi[k]) / 2);
const radius = Math.hypot(...hi.map((h, k) => h - lo[k])) / 2;
const W = 320, H = 240, fy = H / 2 / Math.tan((40 / 2) * Math.PI / 180), fx = fy;
const sub = (a, b) => a.map((x, i) => x - b[i]);
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => { const l = Math.hypot(...a); return a.map((x) => x / l); };
const dotp = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

fs.mkdirSync(path.join(out, 'images'), { recursive: true });
const images = [];
for (let i = 0; i < n; i++) {
  const az = (2 * Math.PI * i) / n, el = (15 * Math.PI) / 180, d = radius * 2.8;
  const eye = [center[0] + d * Math.sin(az) * Math.cos(el), center[1] + d * Math.sin(el), center[2] + d * Math.cos(az) * Math.cos(el)];
  const z = unit(sub(center, eye)), x = unit(cross(z, [0, 1, 0])), y = cross(z, x);
  const R = [x, y, z];
  const t = R.map((r) => -dotp(r, eye));
  const rgb = Buffer.alloc(W * H * 3);
  for (let py = 0; py < H; py++)
    for (let px = 0; px < W; px++) {
      const o = (py * W + px) * 3;
      const bar = Math.floor(px / (W / n)) === i;  // the view's own column
      rgb[o] = bar ? 250 : (px * 255) / W;
      rgb[o + 1] = bar ? 40 : (py * 255) / H;
      rgb[o + 2] = (i * 255) / Math.max(1, n - 1);
    }
  const name = String(i).padStart(3, '0') + '.png';
  fs.writeFileSync(path.join(out, 'images', name), encodePNG(W, H, rgb));
  images.push({ name, image: 'images/' + name, K: [[fx, 0, W / 2], [0, fy, H / 2], [0, 0, 1]], R, t });
}
fs.writeFileSync(path.join(out, 'cameras.json'), JSON.stringify({ width: W, height: H, images }, null, 1));

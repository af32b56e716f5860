// Pictures through a lens and silhouette overlap, for the presentation-mode browser tests.
import { decodePNG, encodePNG, rgbAt } from './png.mjs';

// Radial/tangential distortion of a W x H picture: each output (distorted) pixel samples the
// pinhole picture at the undistorted point (fixed-point inverse of OpenCV's model, as
// core/camera.cpp's undistort). K: [[fx,0,cx],[0,fy,cy],...] in texforge's pixel convention.
export function distortPicture(img, K, dist) {
  const W = img.width, H = img.height;
  const [fx, , cx] = K[0], [, fy, cy] = K[1];
  const [k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0] = dist;
  const out = Buffer.alloc(W * H * 3);
  for (let y = 0; y < H; y++)
    for (let x = 0; x < W; x++) {
      const xd = (x + 0.5 - cx) / fx, yd = (y + 0.5 - cy) / fy;
      let u = xd, v = yd;
      for (let it = 0; it < 40; it++) {
        const r2 = u * u + v * v, radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
        u = (xd - (2 * p1 * u * v + p2 * (r2 + 2 * u * u))) / radial;
        v = (yd - (p1 * (r2 + 2 * v * v) + 2 * p2 * u * v)) / radial;
      }
      const sx = u * fx + cx - 0.5, sy = v * fy + cy - 0.5;
      const x0 = Math.floor(sx), y0 = Math.floor(sy), a = sx - x0, b = sy - y0;
      const at = (px, py, c) => (px < 0 || py < 0 || px >= W || py >= H ? 0 : rgbAt(img, px, py)[c]);
      for (let c = 0; c < 3; c++)
        out[(y * W + x) * 3 + c] = Math.round((at(x0, y0, c) * (1 - a) + at(x0 + 1, y0, c) * a) * (1 - b) +
          (at(x0, y0 + 1, c) * (1 - a) + at(x0 + 1, y0 + 1, c) * a) * b);
    }
  return { png: encodePNG(W, H, out), image: decodePNG(encodePNG(W, H, out)) };
}

// Silhouette IoU of two same-size pictures' foregrounds: pixels further (sum of |channel
// differences|) from their background colour than half the picture's largest such distance.
export function silhouetteIoU(a, bgA, b, bgB) {
  const w = a.width, h = a.height;
  const d = (img, bg, x, y) => { const c = rgbAt(img, x, y); return Math.abs(c[0] - bg[0]) + Math.abs(c[1] - bg[1]) + Math.abs(c[2] - bg[2]); };
  const half = (img, bg) => { let m = 0; for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) m = Math.max(m, d(img, bg, x, y)); return m / 2; };
  const ta = half(a, bgA), tb = half(b, bgB);
  let inter = 0, uni = 0;
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      const p = d(a, bgA, x, y) > ta, q = d(b, bgB, x, y) > tb;
      if (p && q) inter++;
      if (p || q) uni++;
    }
  return uni ? inter / uni : 0;
}

// texforge embed: the pure parts of <texforge-model> (embed.js), free of the DOM and of three.js.

// "AZ EL DIST" (spaces or commas; missing parts default to 30 20 1.1) -> [az, el, dist].
export function parseOrbit(text) {
  const d = [30, 20, 1.1];
  if (!text) return d;
  const parts = String(text).trim().split(/[\s,]+/).map(Number);
  return d.map((v, i) => (Number.isFinite(parts[i]) && (i < 2 || parts[i] > 0) ? parts[i] : v));
}

// Unit vector from the centre to the camera: texforge render's orbit convention (y up; azimuth 0
// on +z, +90 on +x; elevation up, clamped to +-89.9 degrees).
export function orbitDirection(azDeg, elDeg) {
  const az = (azDeg * Math.PI) / 180, el = (Math.max(-89.9, Math.min(89.9, elDeg)) * Math.PI) / 180;
  return [Math.cos(el) * Math.sin(az), Math.sin(el), Math.cos(el) * Math.cos(az)];
}

// The smallest distance at which every corner of `box` ({min, max} with x y z) projects inside a
// view looking at `center` along -dir, tan(half fov) = tx across and ty up: render.cpp's
// fitting_distance, so that the 3D view and the poster texforge renders frame the model alike.
export function fittingDistance(box, center, dir, tx, ty) {
  const f = [-dir[0], -dir[1], -dir[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const right = norm(cross(f, [0, 1, 0])), down = cross(f, right);
  let d = 0;
  for (let i = 0; i < 8; i++) {
    const q = [(i & 1 ? box.max.x : box.min.x) - center.x, (i & 2 ? box.max.y : box.min.y) - center.y,
      (i & 4 ? box.max.z : box.min.z) - center.z];
    const x = dot(right, q), y = dot(down, q), z = dot(f, q);
    d = Math.max(d, Math.abs(x) / tx - z, Math.abs(y) / ty - z, 1e-6 - z);
  }
  return d > 0 && Number.isFinite(d) ? d : 1;
}

// Base64 (the file:// data scripts) -> bytes.
export function base64ToBytes(b64) {
  const bin = atob(b64);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

// Presentation-mode geometry, free of the DOM so it reads (and can be checked) on its own:
// photographed views from views.json as three.js cameras, angles between viewpoints, and the
// projection that puts a photo's pinhole camera onto a canvas of another aspect.
import * as THREE from 'three';

// A views.json entry -> { position, quaternion, forward } in world coordinates.
export function viewPose(view) {
  const position = new THREE.Vector3().fromArray(view.position);
  const quaternion = new THREE.Quaternion().fromArray(view.quaternion).normalize();
  const forward = new THREE.Vector3(0, 0, -1).applyQuaternion(quaternion);
  return { position, quaternion, forward };
}

// The angle in degrees between two viewpoints seen from `target`: what the user changes by orbiting.
export function viewpointAngle(target, eyeA, eyeB) {
  const a = new THREE.Vector3().subVectors(eyeA, target).normalize();
  const b = new THREE.Vector3().subVectors(eyeB, target).normalize();
  return THREE.MathUtils.radToDeg(Math.acos(THREE.MathUtils.clamp(a.dot(b), -1, 1)));
}

// The photographed view nearest to `eye` (seen from `target`): { index, degrees }, index -1 if none.
export function nearestView(target, eye, poses) {
  let best = { index: -1, degrees: Infinity };
  poses.forEach((p, index) => {
    const degrees = viewpointAngle(target, eye, p.position);
    if (degrees < best.degrees) best = { index, degrees };
  });
  return best;
}

// How a W x H photo sits in a canvas when fitted whole ("contain"): scale and top-left offset.
export function fitContain(canvasW, canvasH, photoW, photoH) {
  const scale = Math.min(canvasW / photoW, canvasH / photoH);
  return { scale, x: (canvasW - photoW * scale) / 2, y: (canvasH - photoH * scale) / 2 };
}

// OpenGL projection of a pinhole camera with intrinsics in pixels (texforge/OpenCV convention: the
// top-left pixel's centre at (0.5, 0.5), so the image spans [0, w] x [0, h]) on a w x h viewport.
// three.js view space looks down -z with +y up: u = fx x / -z + cx, v = fy y / z + cy (v down).
export function intrinsicsProjection(fx, fy, cx, cy, w, h, near, far) {
  const m = new THREE.Matrix4();
  m.set(
    (2 * fx) / w, 0, 1 - (2 * cx) / w, 0,
    0, (2 * fy) / h, (2 * cy) / h - 1, 0,
    0, 0, -(far + near) / (far - near), (-2 * far * near) / (far - near),
    0, 0, -1, 0);
  return m;
}

// The projection that shows exactly the photo of `view` fitted into a canvas (letterboxed like
// the photo element with object-fit: contain), so the 3D model and the photo line up.
export function photoProjection(view, canvasW, canvasH, near, far) {
  const f = fitContain(canvasW, canvasH, view.width, view.height);
  return intrinsicsProjection(view.fx * f.scale, view.fy * f.scale, view.cx * f.scale + f.x, view.cy * f.scale + f.y,
    canvasW, canvasH, near, far);
}

// Element-wise blend of two perspective projections: still a perspective frustum (same zero
// pattern), moving smoothly between them while the camera animates onto a photo.
export function blendProjection(a, b, t) {
  const m = new THREE.Matrix4();
  for (let i = 0; i < 16; i++) m.elements[i] = a.elements[i] * (1 - t) + b.elements[i] * t;
  return m;
}

export function smoothstep(t) {
  const x = Math.min(Math.max(t, 0), 1);
  return x * x * (3 - 2 * x);
}

// Smooth vertex normals for a geometry that has none, averaged over every vertex at the same
// position (texforge's GLBs split vertices at UV seams; averaging per glTF vertex would show the
// seams as shading creases, and three.js would otherwise shade the mesh flat).
export function smoothNormalsByPosition(geometry) {
  const pos = geometry.attributes.position;
  const index = geometry.index ? geometry.index.array : null;
  const count = index ? index.length : pos.count;
  const key = (i) => `${pos.getX(i)},${pos.getY(i)},${pos.getZ(i)}`;
  const group = new Map(), id = new Uint32Array(pos.count);
  for (let i = 0; i < pos.count; i++) {
    const k = key(i);
    if (!group.has(k)) group.set(k, group.size);
    id[i] = group.get(k);
  }
  const acc = new Float32Array(group.size * 3);
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  for (let t = 0; t + 2 < count; t += 3) {
    const i0 = index ? index[t] : t, i1 = index ? index[t + 1] : t + 1, i2 = index ? index[t + 2] : t + 2;
    a.fromBufferAttribute(pos, i0); b.fromBufferAttribute(pos, i1); c.fromBufferAttribute(pos, i2);
    const n = b.sub(a).cross(c.sub(a));  // area-weighted face normal
    for (const i of [i0, i1, i2]) { acc[id[i] * 3] += n.x; acc[id[i] * 3 + 1] += n.y; acc[id[i] * 3 + 2] += n.z; }
  }
  const normals = new Float32Array(pos.count * 3);
  for (let i = 0; i < pos.count; i++) {
    const g = id[i] * 3, l = Math.hypot(acc[g], acc[g + 1], acc[g + 2]) || 1;
    normals[i * 3] = acc[g] / l; normals[i * 3 + 1] = acc[g + 1] / l; normals[i * 3 + 2] = acc[g + 2] / l;
  }
  geometry.setAttribute('normal', new THREE.BufferAttribute(normals, 3));
}

// ---- look (issue 14): lens distortion, the photos' background, the start view ----

// views.json "dist": [k1, k2, p1, p2, k3] (OpenCV's Brown-Conrady model on normalized
// coordinates, as core/camera.hpp); absent or all zero: a pinhole photo.
export function hasDistortion(view) {
  return Array.isArray(view.dist) && view.dist.some((k) => k !== 0);
}

// Normalized undistorted (x, y) -> distorted, exactly as texforge's distort() / OpenCV.
export function distortNormalized(dist, x, y) {
  const [k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0] = dist;
  const r2 = x * x + y * y, radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return [x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y];
}

// The pinhole image of the photo's camera (same fx fy cx cy, w x h) from the distorted photo:
// each output pixel samples the photo where the lens put it (bilinear). RGBA arrays; pixels the
// photo does not cover are transparent.
export function undistortPixels(src, dst, w, h, view) {
  const { fx, fy, cx, cy } = view;
  for (let y = 0; y < h; y++)
    for (let x = 0; x < w; x++) {
      const [xd, yd] = distortNormalized(view.dist, (x + 0.5 - cx) / fx, (y + 0.5 - cy) / fy);
      const u = xd * fx + cx - 0.5, t = yd * fy + cy - 0.5;  // source pixel (centres at integers)
      const o = (y * w + x) * 4;
      if (!(u >= -0.5 && t >= -0.5 && u <= w - 0.5 && t <= h - 0.5)) { dst[o + 3] = 0; continue; }
      const x0 = Math.min(Math.max(Math.floor(u), 0), w - 1), y0 = Math.min(Math.max(Math.floor(t), 0), h - 1);
      const x1 = Math.min(x0 + 1, w - 1), y1 = Math.min(y0 + 1, h - 1);
      const a = Math.min(Math.max(u - x0, 0), 1), b = Math.min(Math.max(t - y0, 0), 1);
      for (let c = 0; c < 4; c++) {
        const p00 = src[(y0 * w + x0) * 4 + c], p10 = src[(y0 * w + x1) * 4 + c];
        const p01 = src[(y1 * w + x0) * 4 + c], p11 = src[(y1 * w + x1) * 4 + c];
        dst[o + c] = (p00 * (1 - a) + p10 * a) * (1 - b) + (p01 * (1 - a) + p11 * a) * b;
      }
    }
}

// The photo's backdrop colour [r, g, b]: the per-channel median of its border pixels when at
// least 90% of them lie within 8 levels of it (a uniform backdrop), else null.
export function borderColour(rgba, w, h) {
  const px = [];
  const at = (x, y) => { const o = (y * w + x) * 4; px.push([rgba[o], rgba[o + 1], rgba[o + 2]]); };
  for (let x = 0; x < w; x++) { at(x, 0); at(x, h - 1); }
  for (let y = 1; y < h - 1; y++) { at(0, y); at(w - 1, y); }
  if (!px.length) return null;
  const median = [0, 1, 2].map((c) => px.map((p) => p[c]).sort((a, b) => a - b)[px.length >> 1]);
  const near = px.filter((p) => Math.max(...p.map((q, c) => Math.abs(q - median[c]))) <= 8).length;
  return near >= 0.9 * px.length ? median : null;
}

// --start-view / ?view=: "AZ,EL" (degrees) -> { orbit: [az, el], photo: -1 }; a photo's name
// (with or without its extension) or index -> { photo: i }; empty -> null; unknown -> null + warning.
export function parseStartView(text, views) {
  if (!text) return null;
  const m = String(text).match(/^\s*(-?[\d.]+)\s*,\s*(-?[\d.]+)\s*$/);
  if (m) return { orbit: [parseFloat(m[1]), parseFloat(m[2])], photo: -1 };
  const base = (n) => String(n).replace(/\.[^.]*$/, '');
  let i = views.findIndex((w) => w.name === text);
  if (i < 0) i = views.findIndex((w) => base(w.name) === base(text));
  if (i < 0 && /^\d+$/.test(text) && +text < views.length) i = +text;
  if (i >= 0) return { photo: i };
  console.warn(`start view '${text}': neither AZ,EL nor the name of a photo`);
  return null;
}

// A smoothed copy of an OBJ (positions and faces only; uniform Laplacian smoothing): a "low-poly"
// whose surface differs from the original, so a bake of the original onto it has a normal map
// with visible detail (a bake of a mesh onto itself gives a flat one).
//   node smooth_obj.mjs IN.obj OUT.obj ITERATIONS
import fs from 'node:fs';

const [input, output, iterArg] = process.argv.slice(2);
const pos = [], faces = [];
for (const line of fs.readFileSync(input, 'utf8').split('\n')) {
  const t = line.trim().split(/\s+/);
  if (t[0] === 'v') pos.push(t.slice(1, 4).map(Number));
  else if (t[0] === 'f') faces.push(t.slice(1).map((c) => parseInt(c.split('/')[0], 10) - 1));
}
const nbr = pos.map(() => new Set());
for (const f of faces)
  for (let i = 0; i < f.length; i++) {
    nbr[f[i]].add(f[(i + 1) % f.length]);
    nbr[f[(i + 1) % f.length]].add(f[i]);
  }
let p = pos;
for (let it = 0; it < parseInt(iterArg || '10', 10); it++)
  p = p.map((v, i) => {
    if (!nbr[i].size) return v;
    const m = [0, 0, 0];
    for (const j of nbr[i]) for (let k = 0; k < 3; k++) m[k] += p[j][k] / nbr[i].size;
    return v.map((x, k) => 0.5 * x + 0.5 * m[k]);
  });
fs.writeFileSync(output, p.map((v) => `v ${v.join(' ')}`).join('\n') + '\n' + faces.map((f) => `f ${f.map((i) => i + 1).join(' ')}`).join('\n') + '\n');

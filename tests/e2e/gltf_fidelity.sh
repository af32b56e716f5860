#!/usr/bin/env bash
# glTF fidelity through the CLI (issue 14 part 0), on inputs made here (a few KB, a few seconds):
#  - an OBJ with Latin-1 names, an MTL with d 0.5 / Pr / Pm / Ke and two materials sharing one
#    image: `info --json` is valid JSON with the names in UTF-8; the GLB has alphaMode BLEND, the
#    factors, one image, NORMAL; it passes the Khronos validator (when installed);
#  - `convert X.gltf -o other/Y.obj` with an external image writes the image beside Y and the MTL
#    points at it;
#  - a glTF with animations/cameras converts with one warning naming the counts;
#  - a PLY header line "Created by Blender 2.49" is skipped with a warning.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$2"; then echo "FAIL: $1"; fail=1; fi; }

mkdir -p "$tmp/in" "$tmp/other"
cp "$src/tests/data/wood.png" "$tmp/in/wood.png"
printf 'newmtl caf\xe9\nKd 1 1 1\nd 0.5\nmap_Kd wood.png\nnewmtl metal\nKd 0.5 0.5 0.5\nPr 0.25\nPm 1\nKe 0 0.5 0\nmap_Kd wood.png\n' >"$tmp/in/m.mtl"
printf 'mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.2\nvt 0 0\nvt 1 0\nvt 0 1\ng gr\xfcn\nusemtl caf\xe9\nf 1/1 2/2 3/3\nusemtl metal\nf 2/2 4/1 3/3\n' >"$tmp/in/m.obj"

# info --json: valid JSON, names converted.
if "$TEXFORGE" info --json "$tmp/in/m.obj" >"$tmp/info.json" 2>"$tmp/err"; then
  check "info --json names" "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); s=json.dumps(d, ensure_ascii=False); sys.exit(0 if \"café\" in s and \"grün\" in s else 1)' '$tmp/info.json'"
else
  echo "FAIL: info --json on Latin-1 names: $(cat "$tmp/err")"; fail=1
fi

# GLB: material model, one image, normals.
if "$TEXFORGE" convert "$tmp/in/m.obj" -o "$tmp/m.glb" -q 2>"$tmp/err"; then
  python3 - "$tmp/m.glb" <<'EOF' || { echo "FAIL: GLB content"; fail=1; }
import json, struct, sys
b = open(sys.argv[1], 'rb').read()
n = struct.unpack('<I', b[12:16])[0]
d = json.loads(b[20:20 + n])
m = {x['name']: x for x in d['materials']}
ok = True
def want(cond, what):
    global ok
    if not cond: print('  ' + what); ok = False
want(m['café'].get('alphaMode') == 'BLEND', 'd 0.5 -> alphaMode BLEND')
want(abs(m['metal']['pbrMetallicRoughness']['roughnessFactor'] - 0.25) < 1e-6, 'Pr 0.25')
want(m['metal']['pbrMetallicRoughness']['metallicFactor'] == 1, 'Pm 1')
want(m['metal'].get('emissiveFactor') == [0, 0.5, 0], 'Ke')
want(len(d['images']) == 1, 'one image for two materials (got %d)' % len(d['images']))
want(all('NORMAL' in p['attributes'] for p in d['meshes'][0]['primitives']), 'NORMAL written')
sys.exit(0 if ok else 1)
EOF
  if [ -d "$src/node_modules/gltf-validator" ] && command -v node >/dev/null; then
    node "$src/tests/e2e/gltf_validate.mjs" "$tmp/m.glb" >"$tmp/val" || { echo "FAIL: validator"; cat "$tmp/val"; fail=1; }
  fi
else
  echo "FAIL: convert to GLB: $(cat "$tmp/err")"; fail=1
fi

# .gltf with an external image (and an animation, a camera) -> OBJ in another folder.
python3 - "$tmp/in/x.gltf" <<'EOF'
import base64, json, struct, sys
pos = struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 1, 0)
uv = struct.pack('<6f', 0, 0, 1, 0, 0, 1)
buf = pos + uv
d = {"asset": {"version": "2.0"},
     "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
     "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
     "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                   {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}],
     "images": [{"uri": "wood.png"}], "textures": [{"source": 0}],
     "materials": [{"name": "w", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
     "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
     "nodes": [{"mesh": 0}, {"camera": 0}], "scenes": [{"nodes": [0, 1]}], "scene": 0,
     "cameras": [{"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}}],
     "animations": [{"channels": [], "samplers": []}]}
open(sys.argv[1], 'w').write(json.dumps(d))
EOF
if "$TEXFORGE" convert "$tmp/in/x.gltf" -o "$tmp/other/y.obj" -q 2>"$tmp/err"; then
  check "dropped-content warning: $(cat "$tmp/err")" "grep -q 'dropped on read.*1 animation, 1 camera' '$tmp/err'"
  check "image written beside y.obj" "[ -f '$tmp/other/wood.png' ] && cmp -s '$tmp/other/wood.png' '$src/tests/data/wood.png'"
  check "MTL points beside y.obj: $(grep map_Kd "$tmp/other/y.mtl")" "grep -qx 'map_Kd wood.png' '$tmp/other/y.mtl'"
else
  echo "FAIL: convert gltf -> obj: $(cat "$tmp/err")"; fail=1
fi

# PLY header line that is not a keyword.
printf 'ply\nformat ascii 1.0\nCreated by Blender 2.49 - www.blender.org, source file: ''\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >"$tmp/in/b.ply"
if "$TEXFORGE" info "$tmp/in/b.ply" >"$tmp/out" 2>"$tmp/err"; then
  check "PLY warning: $(cat "$tmp/err")" "grep -q ':3: header line .Created by Blender 2.49.* is not a PLY keyword; skipped' '$tmp/err'"
else
  echo "FAIL: PLY with a 'Created by' line: $(cat "$tmp/err")"; fail=1
fi

[ $fail -eq 0 ] && echo "gltf fidelity: all checks passed"
exit $fail

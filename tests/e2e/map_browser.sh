#!/usr/bin/env bash
# `texforge map` in real headless Chromium (tests/e2e/map_browser.mjs): Spot as a .wrl and a .bmp
# photo of it rendered by texforge from a known camera are opened through the page (drop and file
# input), 3 + 3 points are clicked where the camera projects three chosen vertices, Map textures
# the mesh (the mesh canvas takes the photo's colours), the paper's error cases each show their
# message, and Save writes a GLB the Khronos validator accepts plus a landmarks JSON that
# `texforge texture --image --landmarks` accepts.
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh" gltf-validator
py=/usr/bin/python3
[ -x "$py" ] || py=python3
fail=0
"$TEXFORGE" map --help >"$tmp/help" 2>&1 && grep -q -- "--projection" "$tmp/help" && grep -q -- "--no-browser" "$tmp/help" &&
  echo "ok   map --help" || { echo "FAIL map --help: $(cat "$tmp/help")"; fail=1; }
"$TEXFORGE" map "$tmp/missing.wrl" --no-browser >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "missing.wrl" "$tmp/err" && echo "ok   a missing MESH is an error before serving" ||
  { echo "FAIL missing MESH: rc $rc $(cat "$tmp/err")"; fail=1; }
"$TEXFORGE" map "$src/data/spot/spot.obj" "$src/README.md" --no-browser >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "not a photo file" "$tmp/err" && echo "ok   a PHOTO of the wrong type is an error before serving" ||
  { echo "FAIL wrong PHOTO type: rc $rc $(cat "$tmp/err")"; fail=1; }

"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.wrl" -q || { echo "FAIL: convert spot to VRML"; exit 1; }
"$TEXFORGE" render "$src/data/spot/spot.obj" --turntable 1 --elevation 0 --frames "$tmp/frames" --size 320x320 -q ||
  { echo "FAIL: texforge render"; exit 1; }
# The photo as BMP, the three vertices to click (facing the camera, well spread) and where the
# camera sees them, and the files of the error cases.
"$py" - "$tmp" "$src/data/spot/spot.obj" "$src/tests/e2e" <<'PY' || { echo "FAIL: test files"; exit 1; }
import itertools, json, math, struct, sys
sys.path.insert(0, sys.argv[3])
from pngio import read_png, pixel
tmp, spot = sys.argv[1], sys.argv[2]
cams = json.load(open(tmp + "/frames/cameras.json"))
im = cams["images"][0]
K, R, t = im["K"], im["R"], im["t"]
K = [K[i * 3:i * 3 + 3] for i in range(3)] if len(K) == 9 else K
R = [R[i * 3:i * 3 + 3] for i in range(3)] if len(R) == 9 else R
w, h, depth, ch, rows = read_png(tmp + "/frames/images/" + sorted(__import__("os").listdir(tmp + "/frames/images"))[0])
# 24-bit BMP, bottom-up rows padded to 4 bytes.
stride = (w * 3 + 3) // 4 * 4
data = bytearray()
for y in range(h - 1, -1, -1):
    row = bytearray()
    for x in range(w):
        p = pixel(rows, depth, ch, x, y)
        row += bytes([p[2], p[1], p[0]])
    data += row + b"\0" * (stride - len(row))
open(tmp + "/photo.bmp", "wb").write(b"BM" + struct.pack("<IHHI", 54 + len(data), 0, 0, 54) +
    struct.pack("<IiiHHIIiiII", 40, w, h, 1, 24, 0, len(data), 2835, 2835, 0, 0) + data)
V = [list(map(float, l.split()[1:4])) for l in open(spot) if l.startswith("v ")]
F = [[int(x.split("/")[0]) - 1 for x in l.split()[1:4]] for l in open(spot) if l.startswith("f ")]
N = [[0.0, 0.0, 0.0] for _ in V]
for a, b, c in F:
    u = [V[b][k] - V[a][k] for k in range(3)]; q = [V[c][k] - V[a][k] for k in range(3)]
    n = [u[1] * q[2] - u[2] * q[1], u[2] * q[0] - u[0] * q[2], u[0] * q[1] - u[1] * q[0]]
    for v in (a, b, c):
        for k in range(3): N[v][k] += n[k]
C = [-sum(R[k][r] * t[k] for k in range(3)) for r in range(3)]
def proj(X):
    c = [sum(R[r][k] * X[k] for k in range(3)) + t[r] for r in range(3)]
    return [K[0][0] * c[0] / c[2] + K[0][2], K[1][1] * c[1] / c[2] + K[1][2]]
def facing(i):
    d = [C[k] - V[i][k] for k in range(3)]
    return sum(N[i][k] * d[k] for k in range(3)) / (math.hypot(*N[i]) * math.hypot(*d) + 1e-30)
cand = [i for i in range(0, len(V), 7) if facing(i) > 0.9 and 20 < proj(V[i])[0] < w - 20 and 20 < proj(V[i])[1] < h - 20][:40]
def area(a, b, c):
    return abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) / 2
three = max(itertools.combinations(cand, 3), key=lambda s: area(*(proj(V[i]) for i in s)))
json.dump({"width": w, "height": h, "picks": [{"vertex": i, "pixel": proj(V[i]), "position": V[i]} for i in three]},
          open(tmp + "/picks.json", "w"))
open(tmp + "/empty.wrl", "wb").close()
open(tmp + "/broken.wrl", "w").write("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 x")
open(tmp + "/broken.bmp", "wb").write(b"BM" + b"\x00" * 10 + b"not really a bitmap")
open(tmp + "/notes.txt", "w").write("not a mesh\n")
PY
out="${MAP_TEST_OUT:-$tmp/shots}"
mkdir -p "$out"
cd "$src" && timeout 120 node "$src/tests/e2e/map_browser.mjs" "$TEXFORGE" "$tmp" "$out" || fail=1
if [ -f "$tmp/saved.glb" ]; then
  node "$src/tests/e2e/gltf_validate.mjs" "$tmp/saved.glb" >"$tmp/val" 2>&1 && echo "ok   saved GLB passes the Khronos validator" ||
    { echo "FAIL saved GLB: $(cat "$tmp/val")"; fail=1; }
  if "$TEXFORGE" texture "$tmp/spot.wrl" --image "$tmp/photo.bmp" --landmarks "$tmp/saved.landmarks.json" \
       --landmark-model orthographic --resolution 256 -o "$tmp/cli.glb" --json -q >"$tmp/cli.json" 2>"$tmp/err"; then
    "$py" -c 'import json,sys; a=json.load(open(sys.argv[1])); print("ok   texture --landmarks OUT.landmarks.json reproduces the fit (rms %.3f px, %s)" % (a["landmark_rms_px"], a["landmark_camera"]))' "$tmp/cli.json"
  else
    echo "FAIL texture --image --landmarks on the saved landmarks: $(cat "$tmp/err")"; fail=1
  fi
  # The API without the page: MESH PHOTO --landmarks at start, Map, Save as OBJ + MTL + PNG.
  "$py" - "$TEXFORGE" "$tmp" <<'PY' || fail=1
import json, os, re, subprocess, sys, urllib.request, urllib.error
texforge, tmp = sys.argv[1:3]
bad = 0
def check(ok, what):
    global bad
    print(("ok   " if ok else "FAIL ") + what)
    bad += not ok
def call(base, path, body=None):
    req = urllib.request.Request(base + path, data=body, method="POST" if body is not None else "GET")
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())
for out in ["", tmp + "/api/saved.obj"]:
    args = [texforge, "map", tmp + "/spot.wrl", tmp + "/photo.bmp", "--landmarks", tmp + "/saved.landmarks.json",
            "--projection", "parallel", "--resolution", "64", "--no-browser"] + (["-o", out] if out else [])
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    base = re.search(r"(http://\S+)", proc.stdout.readline()).group(1)
    st = call(base, "api/state")[1]
    check(len(st["landmarks"]) == 3 and st["mesh"]["name"] == "spot.wrl" and st["photo"]["width"] > 0,
          "map MESH PHOTO --landmarks: loaded at start with 3 pairs")
    code, j = call(base, "api/save", b"{}")
    check(code == 422 and "Map first" in j.get("error", "") if out else "-o" in j.get("error", ""),
          "Save before Map / without -o: %s" % j.get("error"))
    code, j = call(base, "api/map", json.dumps({"landmarks": st["landmarks"], "projection": "parallel"}).encode())
    check(code == 200 and j["camera"] == "parallel", "POST api/map -> %s %s" % (code, j.get("error", "rms %.3f" % j.get("rms_px", -1))))
    code, j = call(base, "api/map", json.dumps({"landmarks": st["landmarks"][:2], "projection": "parallel"}).encode())
    check(code == 422 and "3" in j.get("error", ""), "Map with 2 pairs: %s" % j.get("error"))
    if out:
        os.makedirs(tmp + "/api", exist_ok=True)
        code, j = call(base, "api/save", b"{}")
        files = [tmp + "/api/" + f for f in ("saved.obj", "saved.mtl", "saved_texture.png", "saved.landmarks.json")]
        check(code == 200 and all(os.path.getsize(f) > 0 for f in files if os.path.exists(f)) and all(map(os.path.exists, files)),
              "Save as OBJ writes .obj .mtl _texture.png .landmarks.json: %s" % (j.get("written") or j.get("error")))
        check("map_Kd saved_texture.png" in open(files[1]).read(), "the MTL names the texture")
    proc.send_signal(2)
    check(proc.wait(timeout=10) == 0, "stops on SIGINT")
sys.exit(1 if bad else 0)
PY
else
  echo "FAIL Save wrote no $tmp/saved.glb"; fail=1
fi
exit $fail

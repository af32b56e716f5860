#!/usr/bin/env bash
# texforge morph end to end: the bundled Spot (a textured "scan") -> a light model and the scan, both
# with the fused relief texture; every output file, the JSON report, the Khronos validator on both
# GLBs; bad input (empty mesh, point cloud, bad --light, photos that see nothing): one-line errors,
# exit 1, no output folder.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3
spot="$src/data/spot/spot.obj"

# 1. Spot (5,856 faces, textured) -> 600 faces, 256^2 maps.
"$TEXFORGE" morph "$spot" -o "$tmp/out" --faces 600 --resolution 256 --samples 1 --ao-rays 8 --preview-views 2 -q \
  || die "morph of spot"
for f in low.glb high.glb normal.png ao.png height.png relief.png diffuse.png fused.png high_fused.png preview.png morph.json; do
  [ -s "$tmp/out/$f" ] || die "$f missing"
done
"$py" - "$tmp/out" <<'PY' || fail=1
import json, struct, sys
d = sys.argv[1]
r = json.load(open(f"{d}/morph.json"))
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("FAIL:", what); ok = False
check(r["diffuse_source"] == "texture", f"diffuse from {r['diffuse_source']}")
check(0 < r["low"]["faces"] <= 630, f"light model {r['low']['faces']} faces")
check(r["low"]["closed_manifold"], "light model closed two-manifold")
check(r["repair"]["faces_before"] == 5856, "scan faces")
check(0 < r["hausdorff"]["relative"] < 0.03, f"Hausdorff {r['hausdorff']['relative']}")
check(r["decolor"] == "raking" and r["fuse"]["mode"] == "soft-light" and abs(r["fuse"]["top_opacity"] - 0.6) < 1e-6, "defaults")
check(0 < r["colour_delta_e2000"] < 15, f"colour dE {r['colour_delta_e2000']}")
check(r["relief_stddev"] > 0.02, f"relief contrast {r['relief_stddev']}")
check(r["high"]["faces"] >= 5856 and r["high"]["transfer_miss_fraction"] < 0.05, f"high {r['high']}")
for k in ("repair", "simplify", "hausdorff", "unwrap", "bake", "diffuse", "fuse", "transfer", "total"):
    check(k in r["seconds"], f"stage time {k}")
def png_size(p):
    b = open(p, "rb").read(26)
    return struct.unpack(">II", b[16:24])
for f in ("normal", "height", "relief", "diffuse", "fused", "high_fused"):
    check(png_size(f"{d}/{f}.png") == (256, 256), f"{f}.png size")
h0, h1 = r["height_range"]
check(h0 < 0 < h1 and h1 - h0 < 0.05 * r["hausdorff"]["bbox_diagonal"] * 4, f"height range {h0}..{h1}")
sys.exit(0 if ok else 1)
PY
for g in low high; do
  "$TEXFORGE" info "$tmp/out/$g.glb" --json >"$tmp/$g.json" 2>&1 || die "info $g.glb"
done
"$py" - "$tmp" <<'PY' || fail=1
import json, sys
low = json.load(open(f"{sys.argv[1]}/low.json"))
high = json.load(open(f"{sys.argv[1]}/high.json"))
s = json.dumps(low)
if "normal" not in s or low.get("triangles", 0) > 630: print("FAIL: low.glb info", low.get("triangles")); sys.exit(1)
if high.get("triangles", 0) < 5856: print("FAIL: high.glb info"); sys.exit(1)
PY
if [ -d "$src/node_modules/gltf-validator" ] && command -v node >/dev/null; then
  node "$src/tests/e2e/gltf_validate.mjs" "$tmp/out/low.glb" || fail=1
  node "$src/tests/e2e/gltf_validate.mjs" "$tmp/out/high.glb" || fail=1
fi

# 2. Bad input: one line on stderr, exit 1, no output folder.
expect_error() {  # expect_error [-2] NAME PATTERN ARGS...: exit 1 (bad data), or 2 with -2 (bad option)
  local want=1
  if [ "$1" = -2 ]; then want=2; shift; fi
  local name=$1 pat=$2
  shift 2
  rm -rf "$tmp/bad"
  "$TEXFORGE" morph "$@" -o "$tmp/bad" -q >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$?
  [ $rc -eq $want ] || die "$name: exit $rc (want $want): $(cat "$tmp/stderr")"
  [ $want -eq 2 ] || [ "$(wc -l <"$tmp/stderr")" -eq 1 ] || die "$name: stderr is not one line: $(cat "$tmp/stderr")"
  grep -q "$pat" "$tmp/stderr" || die "$name: message '$(cat "$tmp/stderr")' lacks '$pat'"
  [ ! -e "$tmp/bad" ] || die "$name: output left behind"
}
: >"$tmp/empty.obj"
expect_error "empty mesh" "empty" "$tmp/empty.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\n' >"$tmp/points.obj"
expect_error "point cloud" "no faces" "$tmp/points.obj"
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\nf 1 1 2\n' >"$tmp/degenerate.obj"
expect_error "no faces after repair" "no faces left after repair" "$tmp/degenerate.obj"
"$py" -c '
import sys
with open(sys.argv[1], "w") as f:
    for i in range(12000):
        x, y = i % 110, i // 110
        f.write("v %d 0 %d\nv %d.5 0 %d\nv %d 0 %d.5\n" % (x, y, x, y, x, y))
    for i in range(12000):
        f.write("f %d %d %d\n" % (3 * i + 1, 3 * i + 2, 3 * i + 3))
' "$tmp/specks.obj"
expect_error "a cloud of specks" "separate components" "$tmp/specks.obj"
expect_error -2 "zero light" "light" "$spot" --light 0,0,0
expect_error -2 "bad light" "light" "$spot" --light up
# One camera behind Spot looking away from it: no face is seen.
"$py" - "$tmp" <<'PY'
import json, struct, sys, zlib
d = sys.argv[1]
w = h = 32
raw = b"".join(b"\x00" + b"\x80" * (w * 3) for _ in range(h))
def chunk(t, b): return struct.pack(">I", len(b)) + t + b + struct.pack(">I", zlib.crc32(t + b) & 0xffffffff)
open(f"{d}/away.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                                  chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
json.dump({"width": w, "height": h, "images": [{"name": "away.png", "image": "away.png",
           "K": [[30, 0, 16], [0, 30, 16], [0, 0, 1]], "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, -10]}]},
          open(f"{d}/away.json", "w"))
PY
expect_error "photos that see nothing" "visible" "$spot" --faces 300 --resolution 64 --ao-rays 0 --photos "$tmp/away.json"
exit $fail

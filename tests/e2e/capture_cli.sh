#!/usr/bin/env bash
# texforge capture end to end on a scene texforge makes itself: 16 turntable frames of the bundled
# data/spot (texforge render --frames: images, masks, cameras.json), captured back with the masks
# and at small sizes. Checks the GLB (embedded texture), the report (face budget, closed
# two-manifold, coverage, stage timings), --save-masks, segmentation without masks (white
# background: the same hull volume within 3%); bad input gives a one-line error, exit 1
# (2 for usage), and leaves no output behind.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3

"$TEXFORGE" render "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" --turntable 16 --frames "$tmp/f" -q || { echo "FAIL: render --frames"; exit 1; }
small=(--grid 64 --faces 1000 --resolution 256 -q)
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --masks "$tmp/f/masks" -o "$tmp/out/spot.glb" \
  --report "$tmp/r.json" --save-masks "$tmp/sil" "${small[@]}" || die "capture"
[ -s "$tmp/out/spot.glb" ] || die "no GLB"
"$TEXFORGE" info "$tmp/out/spot.glb" | grep -q "texture (embedded" || die "GLB without its texture"
[ "$(ls "$tmp/sil" | wc -l)" = 16 ] || die "--save-masks did not write 16 masks"
"$py" - "$tmp/r.json" <<'PY' || fail=1
import json, sys
r = json.load(open(sys.argv[1]))
ok = r["views"] == 16 and r["faces"]["final"] <= 1000 and r["faces"]["final"] > 500 and r["closed_manifold"] \
     and r["coverage"] > 0.7 and r["volume"]["final"] > 0 and r["hull"]["cells"][0] > 0 \
     and not any(s["segmented"] for s in r["silhouettes"]) \
     and set(r["seconds"]) >= {"silhouettes", "hull", "smooth", "simplify", "unwrap", "texture", "total"}
if not ok: print("FAIL: report", json.dumps(r)[:600])
sys.exit(0 if ok else 1)
PY
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --masks "$tmp/f/masks" -o "$tmp/j.glb" --json "${small[@]}" \
  | "$py" -c "import json,sys; r=json.load(sys.stdin); sys.exit(0 if r['faces']['final'] <= 1000 else 1)" || die "--json report"

# Without masks: the frames' plain white background is segmented; the hull's volume must agree
# with the one carved from the rendered masks (anti-aliased rims make it slightly larger).
"$TEXFORGE" capture --cameras "$tmp/f/cameras.json" --images "$tmp/f/images" -o "$tmp/seg.glb" --report "$tmp/seg.json" "${small[@]}" \
  || die "capture without masks"
"$py" - "$tmp/r.json" "$tmp/seg.json" <<'PY' || fail=1
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
va, vb = a["volume"]["hull"], b["volume"]["hull"]
ok = all(s["segmented"] and s["background"] == "light" for s in b["silhouettes"]) and b["closed_manifold"] \
     and abs(vb - va) < 0.03 * va
if not ok: print(f"FAIL: segmented capture: hull volume {vb} vs {va} with masks; {json.dumps(b['silhouettes'][:2])}")
sys.exit(0 if ok else 1)
PY

# Bad input: one line on stderr, the exit status, no output file.
expect_error() {  # STATUS PATTERN OUTPUT ARGS...
  local status=$1 pattern=$2 out=$3
  shift 3
  "$TEXFORGE" capture "$@" -q 2>"$tmp/err" >/dev/null
  local rc=$?
  [ $rc = "$status" ] || die "capture $*: exit $rc, want $status"
  [ "$(wc -l <"$tmp/err")" = 1 ] || [ "$status" = 2 ] || die "capture $*: not one line: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || die "capture $*: message '$(head -1 "$tmp/err")' lacks '$pattern'"
  [ ! -e "$out" ] || die "capture $*: left $out behind"
}
cams=(--cameras "$tmp/f/cameras.json" --images "$tmp/f/images")
expect_error 2 "capture writes a textured .glb or .gltf" "$tmp/x.obj" "${cams[@]}" -o "$tmp/x.obj"
expect_error 2 "excludes" "$tmp/x.glb" "${cams[@]}" -o "$tmp/x.glb" --voxel 0.01 --accuracy 0.01
expect_error 2 "cameras" "$tmp/x.glb" -o "$tmp/x.glb"
expect_error 1 "mask not found" "$tmp/x.glb" "${cams[@]}" --masks "$tmp/nowhere" -o "$tmp/x.glb"
mkdir -p "$tmp/black"
for m in "$tmp/f/masks/"*.png; do "$py" - "$m" "$tmp/black/$(basename "$m")" <<'PY'
import sys, zlib, struct
# A black 1-channel PNG of the same size as the mask.
d = open(sys.argv[1], 'rb').read()
w, h = struct.unpack('>II', d[16:24])
def chunk(t, b): return struct.pack('>I', len(b)) + t + b + struct.pack('>I', zlib.crc32(t + b) & 0xffffffff)
raw = b''.join(b'\0' + b'\0' * w for _ in range(h))
open(sys.argv[2], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 0, 0, 0, 0)) +
                             chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
PY
done
expect_error 1 "nothing segmented" "$tmp/x.glb" "${cams[@]}" --masks "$tmp/black" -o "$tmp/x.glb" --report "$tmp/x.json"
[ ! -e "$tmp/x.json" ] || die "a failed capture left its report behind"
printf 'not a camera file\n' >"$tmp/bad.json"
expect_error 1 "bad.json" "$tmp/x.glb" --cameras "$tmp/bad.json" -o "$tmp/x.glb"
"$TEXFORGE" capture --help | grep -q -- "--faces" || die "capture --help"
exit $fail

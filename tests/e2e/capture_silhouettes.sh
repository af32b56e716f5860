#!/usr/bin/env bash
# texforge capture's segmentation options end to end (issue 13) on 8 small turntable frames of the
# bundled data/spot (white background, segmented, no masks): --save-masks writes masks and the
# colour-coded debug pictures, the report's silhouettes[i] says what was removed (shadows, the
# multi-view consistency) and added (chromaticity), --no-view-consistency / --no-chroma turn those off, the masks match
# the rendered ones; --segment grabcut and a --background-images plate work; a missing or
# mis-sized plate is a one-line error naming the option, exit 1, no model written.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }
py=/usr/bin/python3
[ -x "$py" ] || py=python3
e2e="$TEXFORGE_SOURCE_DIR/tests/e2e"

"$TEXFORGE" render "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" --turntable 8 --size 160x160 --frames "$tmp/f" -q || { echo "FAIL: render --frames"; exit 1; }
small=(--cameras "$tmp/f/cameras.json" --images "$tmp/f/images" --grid 48 --faces 600 --resolution 128 -q)
"$TEXFORGE" capture "${small[@]}" -o "$tmp/a.glb" --report "$tmp/a.json" --save-masks "$tmp/sil" || die "capture"
[ "$(ls "$tmp/sil"/*.png | wc -l)" = 8 ] || die "--save-masks did not write 8 masks"
[ "$(ls "$tmp/sil/debug"/*.png | wc -l)" = 8 ] || die "--save-masks did not write 8 debug pictures"
"$py" - "$tmp/a.json" "$tmp/sil" "$tmp/f/masks" "$e2e" <<'PY' || fail=1
import json, os, sys
sys.path.insert(0, sys.argv[4])
from pngio import read_png
r = json.load(open(sys.argv[1]))
s = r["silhouettes"]
ok = len(s) == 8 and all(v["segmented"] and v["background"] == "light" and {"holes", "removed", "added"} <= set(v) for v in s) \
     and all(0 <= v["removed"]["shadow_fraction"] < 0.05 for v in s) \
     and all(0 <= v["removed"]["inconsistent_fraction"] < 0.05 and "chroma_pixels" in v["added"] and "pixels" in v["inconsistent_kept"]
             for v in s)
if not ok: print("FAIL: report", json.dumps(s[0])[:400])
ious = []
for name in sorted(os.listdir(sys.argv[3])):
    a, b = read_png(os.path.join(sys.argv[2], name)), read_png(os.path.join(sys.argv[3], name))
    pa = [p >= 128 for row in a[4] for p in row[a[3] - 1::a[3]]]
    pb = [p >= 128 for row in b[4] for p in row[b[3] - 1::b[3]]]
    ious.append(sum(x and y for x, y in zip(pa, pb)) / max(1, sum(x or y for x, y in zip(pa, pb))))
if min(ious) < 0.95: print("FAIL: mask IoU", ious); ok = False
d = read_png(os.path.join(sys.argv[2], "debug", "000.png"))
if d[3] != 3 or (d[0], d[1]) != (160, 160): print("FAIL: debug picture", d[:4]); ok = False
sys.exit(0 if ok else 1)
PY
"$TEXFORGE" capture "${small[@]}" -o "$tmp/g.glb" --segment grabcut --fill-holes none --json \
  | "$py" -c "import json,sys; r=json.load(sys.stdin); sys.exit(0 if all('grabcut_pixels' in v['added'] for v in r['silhouettes']) else 1)" \
  || die "--segment grabcut"

# Multi-view consistency and the chromaticity feature off: nothing removed or added by them.
"$TEXFORGE" capture "${small[@]}" -o "$tmp/n.glb" --no-view-consistency --no-chroma --json \
  | "$py" -c "import json,sys; r=json.load(sys.stdin); sys.exit(0 if all(v['removed']['inconsistent_pixels'] == 0 and v['added']['chroma_pixels'] == 0 for v in r['silhouettes']) else 1)" \
  || die "--no-view-consistency --no-chroma"

# A clean plate (one white image for all views).
"$py" -c "import sys; sys.path.insert(0, '$e2e'); from pngio import write_png; write_png('$tmp/plate.png', 160, 160, 3, [255] * (160 * 160 * 3)); write_png('$tmp/small.png', 80, 80, 3, [255] * (80 * 80 * 3))"
"$TEXFORGE" capture "${small[@]}" -o "$tmp/p.glb" --background-images "$tmp/plate.png" --json \
  | "$py" -c "import json,sys; r=json.load(sys.stdin); sys.exit(0 if all(v['background'] == 'plate' for v in r['silhouettes']) else 1)" \
  || die "--background-images FILE"

# Bad input: one line naming the option, exit 1, nothing written.
check_error() {  # expected-text args...
  local want="$1"; shift
  "$TEXFORGE" capture "${small[@]}" -o "$tmp/bad.glb" "$@" 2>"$tmp/err"
  local rc=$?
  [ $rc = 1 ] || die "$* exited $rc, not 1"
  grep -q -- "$want" "$tmp/err" || die "$*: message lacks '$want': $(cat "$tmp/err")"
  [ "$(wc -l <"$tmp/err")" = 1 ] || die "$*: not one line: $(cat "$tmp/err")"
  [ ! -e "$tmp/bad.glb" ] || die "$*: left a model behind"
}
check_error "--background-images" --background-images "$tmp/nowhere"
mkdir -p "$tmp/plates"
check_error "no plate 000.png" --background-images "$tmp/plates"
check_error "background plate 0 is 80x80" --background-images "$tmp/small.png"
"$TEXFORGE" capture "${small[@]}" -o "$tmp/bad.glb" --fill-holes some 2>/dev/null
[ $? = 2 ] || die "--fill-holes some is not a usage error"
exit $fail

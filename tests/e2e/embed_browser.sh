#!/usr/bin/env bash
# `texforge view --export DIR --embed`: the folder's files, its refusals, and <texforge-model> in
# headless Chromium (tests/e2e/embed_browser.mjs: lazy loading, poster first, progress bar, the
# model, keyboard, presentation mode, file://). Spot (5.8k triangles) with 4 stand-in photos.
# Skips (77) without node, playwright-core (npm ci) or /usr/bin/chromium, except under CI.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh"
fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }

"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert spot"; exit 1; }
node "$src/tests/e2e/viewer_photos.mjs" "$src/data/spot/spot.obj" "$tmp/photos" 4 || exit 1

# Refusals: --embed without --export; bad --embed-view; both exit non-zero with one line naming it.
"$TEXFORGE" view "$tmp/spot.glb" --embed >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -ne 0 ] && grep -q -- "--embed needs --export" "$tmp/err" && ok "--embed without --export refused" || bad "--embed alone: rc $rc $(cat "$tmp/err")"
"$TEXFORGE" view "$tmp/spot.glb" --export "$tmp/x" --embed --embed-view 30 >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 2 ] && grep -q -- "--embed-view" "$tmp/err" && [ ! -e "$tmp/x" ] && ok "bad --embed-view -> exit 2, nothing written" ||
  bad "bad --embed-view: rc $rc $(cat "$tmp/err")"

exp="$tmp/shop"
if "$TEXFORGE" view "$tmp/spot.glb" --photos "$tmp/photos/cameras.json" --export "$exp" --embed --alt 'Spot, a "cow" & friends' \
    --embed-size 480x360 -q 2>"$tmp/err"; then
  missing=""
  for f in index.html snippet.html texforge-embed.js model.glb model.glb.js poster.png views.json views.json.js photos/000.png; do
    [ -s "$exp/$f" ] || missing="$missing $f"
  done
  [ -z "$missing" ] && ok "--embed writes the embed folder" || bad "--embed lacks$missing"
  [ ! -e "$exp/viewer.js" ] && ok "no full-page viewer.js in the embed folder" || bad "viewer.js in the embed folder"
  cmp -s "$exp/model.glb" "$tmp/spot.glb" && ok "model.glb = input" || bad "model.glb differs"
  grep -q 'alt="Spot, a &quot;cow&quot; &amp; friends"' "$exp/snippet.html" && ok "alt text escaped in the snippet" || bad "alt: $(head -2 "$exp/snippet.html")"
  python3 - "$exp" <<'PY' && ok "model.glb.js holds model.glb (base64), poster.png is 480x360" || bad "data script or poster"
import base64, re, struct, sys
d = sys.argv[1]
js = open(d + "/model.glb.js").read()
m = re.fullmatch(r'texforgeData\(document\.currentScript\.src,"([A-Za-z0-9+/=]*)"\);\n', js)
assert m and base64.b64decode(m.group(1)) == open(d + "/model.glb", "rb").read()
png = open(d + "/poster.png", "rb").read()
assert png[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", png[16:24]) == (480, 360)
PY
  # Again: replaces the previous export.
  "$TEXFORGE" view "$tmp/spot.glb" --export "$exp" --embed -q 2>"$tmp/err" && [ ! -e "$exp/photos" ] &&
    ok "a second --embed export replaces the first" || bad "re-export: $(cat "$tmp/err")"
  "$TEXFORGE" view "$tmp/spot.glb" --photos "$tmp/photos/cameras.json" --export "$exp" --embed --embed-size 480x360 -q 2>"$tmp/err" ||
    bad "re-export with photos: $(cat "$tmp/err")"
else
  bad "--embed export: $(cat "$tmp/err")"
fi
[ $fail -eq 0 ] || exit 1
out="${EMBED_TEST_OUT:-$tmp/shots}"
cd "$src" && timeout 120 node "$src/tests/e2e/embed_browser.mjs" "$exp" "$out" || exit 1

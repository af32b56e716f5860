#!/usr/bin/env bash
# `texforge view`: --help, the HTTP server against raw sockets (view_server.py: only its own
# files, traversal -> 404, Range (206/416) and ETag (304), malformed requests survived, 127.0.0.1, SIGINT; `texforge map`'s
# bounded API bodies), --port conflicts, and
# --export's static folder (contents, replace, refusal to overwrite a foreign folder).
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
command -v node >/dev/null || { echo "SKIP: node missing (the test photos are written by a node script)"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok   $*"; }
bad() { echo "FAIL $*"; fail=1; }

"$TEXFORGE" view --help >"$tmp/help" 2>&1 && grep -q -- "--photos" "$tmp/help" && grep -q -- "--export" "$tmp/help" &&
  grep -q -- "--no-browser" "$tmp/help" && ok "view --help" || bad "view --help: $(cat "$tmp/help")"
"$TEXFORGE" view >/dev/null 2>&1; [ $? -eq 2 ] && ok "no MODEL -> exit 2" || bad "no MODEL should be a usage error"
"$TEXFORGE" view "$tmp/missing.glb" --no-browser >/dev/null 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && grep -q "texforge: error:" "$tmp/err" && ok "missing model -> exit 1" || bad "missing model: rc $rc $(cat "$tmp/err")"

"$TEXFORGE" convert "$src/data/spot/spot.obj" -o "$tmp/spot.glb" -q || { echo "FAIL: convert"; exit 1; }
node "$src/tests/e2e/viewer_photos.mjs" "$src/data/spot/spot.obj" "$tmp/photos" 4 || exit 1
python3 "$src/tests/e2e/view_server.py" "$TEXFORGE" "$tmp/spot.glb" "$tmp/photos/cameras.json" "$src/data/spot/spot.obj" || fail=1

# A port in use is an error, not a silent other port.
python3 -c 'import socket,time,sys; s=socket.socket(); s.bind(("127.0.0.1",0)); s.listen(); print(s.getsockname()[1]); sys.stdout.flush(); time.sleep(30)' >"$tmp/port" &
holder=$!
for _ in 1 2 3 4 5 6 7 8 9 10; do [ -s "$tmp/port" ] && break; sleep 0.2; done
timeout 10 "$TEXFORGE" view "$tmp/spot.glb" --no-browser --port "$(cat "$tmp/port")" >/dev/null 2>"$tmp/err"; rc=$?
kill $holder 2>/dev/null
[ $rc -eq 1 ] && grep -q "cannot listen" "$tmp/err" && ok "--port in use -> exit 1" || bad "--port in use: rc $rc $(cat "$tmp/err")"

# --export: a complete static folder; again replaces it; a foreign folder is refused untouched.
exp="$tmp/shop/spot"
if "$TEXFORGE" view "$tmp/spot.glb" --photos "$tmp/photos/cameras.json" --export "$exp" -q 2>"$tmp/err"; then
  missing=""
  for f in index.html viewer.js model.glb views.json photos/000.png photos/003.png; do [ -s "$exp/$f" ] || missing="$missing $f"; done
  [ -z "$missing" ] && ok "--export writes index.html viewer.js model.glb views.json photos/" || bad "--export lacks$missing"
  cmp -s "$exp/model.glb" "$tmp/spot.glb" && ok "exported model.glb = input" || bad "exported model differs"
  cmp -s "$exp/photos/000.png" "$tmp/photos/images/000.png" && ok "exported photo = input" || bad "exported photo differs"
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); assert len(j["views"])==4 and j["views"][0]["photo"]=="photos/000.png"' \
    "$exp/views.json" && ok "exported views.json" || bad "exported views.json"
  [ ! -e "$exp.tmp" ] && [ ! -e "$exp.old" ] && ok "no DIR.tmp / DIR.old left" || bad "temporary export folders left"
  "$TEXFORGE" view "$tmp/spot.glb" --export "$exp" -q && [ ! -e "$exp/photos" ] && ok "export again replaces it (no photos now)" ||
    bad "re-export"
else
  bad "--export: $(cat "$tmp/err")"
fi
mkdir -p "$tmp/mine" && echo keep >"$tmp/mine/notes.txt"
"$TEXFORGE" view "$tmp/spot.glb" --export "$tmp/mine" -q 2>"$tmp/err"; rc=$?
[ $rc -eq 1 ] && [ "$(cat "$tmp/mine/notes.txt")" = keep ] && [ ! -e "$tmp/mine/index.html" ] &&
  ok "--export refuses a foreign non-empty folder" || bad "--export into a foreign folder: rc $rc"
exit $fail

#!/usr/bin/env bash
# CLI contract: --help on every command, --version, exit codes (1 error, 2 usage), one-line
# errors, and no output file left behind when a command fails.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check WANT_RC DESCRIPTION -- command...
  local want=$1 what=$2; shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  if [ $rc -ne "$want" ]; then echo "FAIL: $what: exit $rc, want $want"; cat "$tmp/err"; fail=1; return 1; fi
  return 0
}
one_line_error() {
  if [ "$(wc -l <"$tmp/err")" -ne 1 ] || ! grep -q '^texforge: error: ' "$tmp/err"; then
    echo "FAIL: $1: stderr is not one 'texforge: error:' line:"; cat "$tmp/err"; fail=1
  fi
}

check 0 "--version" -- "$TEXFORGE" --version && grep -q '^texforge [0-9]' "$tmp/out" || { echo "FAIL: version text"; fail=1; }
check 0 "--help" -- "$TEXFORGE" --help
for cmd in info convert repair unwrap stats optimize bake fuse morph texture render capture view edit weather "weather sample" "weather apply"; do
  check 0 "$cmd --help" -- "$TEXFORGE" $cmd --help && grep -q "Usage" "$tmp/out" || { echo "FAIL: $cmd help text"; fail=1; }
done
check 2 "weather without a verb" -- "$TEXFORGE" weather
check 2 "no command" -- "$TEXFORGE"
check 2 "unknown command" -- "$TEXFORGE" frobnicate
check 2 "unknown option" -- "$TEXFORGE" info --bogus x.obj
check 2 "missing argument" -- "$TEXFORGE" convert "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj"

check 1 "missing file" -- "$TEXFORGE" info "$tmp/nope.obj" && one_line_error "missing file"
grep -q "nope.obj: cannot open" "$tmp/err" || { echo "FAIL: missing-file message: $(cat "$tmp/err")"; fail=1; }
check 1 "directory" -- "$TEXFORGE" info "$tmp" && one_line_error "directory"
echo "x" >"$tmp/mesh.xyz"
check 1 "unknown extension" -- "$TEXFORGE" info "$tmp/mesh.xyz" && one_line_error "unknown extension"

# A failing convert leaves nothing behind: bad input, and an unwritable output folder.
printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n' >"$tmp/bad.off"
check 1 "convert bad input" -- "$TEXFORGE" convert "$tmp/bad.off" -o "$tmp/out.ply" && one_line_error "convert bad input"
[ ! -e "$tmp/out.ply" ] || { echo "FAIL: partial output after failed convert"; fail=1; }
printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >"$tmp/good.off"
check 1 "convert to missing folder" -- "$TEXFORGE" convert "$tmp/good.off" -o "$tmp/no/such/dir/out.off" && one_line_error "unwritable"
check 2 "convert to unknown extension" -- "$TEXFORGE" convert "$tmp/good.off" -o "$tmp/out.xyz" &&
  { head -n 1 "$tmp/err" | grep -q "^texforge: error: $tmp/out.xyz: unknown output extension" || { echo "FAIL: bad output ext: $(cat "$tmp/err")"; fail=1; }; }
check 0 "convert good" -- "$TEXFORGE" convert --quiet "$tmp/good.off" -o "$tmp/out.off"
[ -s "$tmp/out.off" ] || { echo "FAIL: convert wrote nothing"; fail=1; }
[ -z "$(ls "$tmp" | grep tmp-)" ] || { echo "FAIL: temporary files left: $(ls "$tmp")"; fail=1; }

# info --json is valid JSON with the documented top-level keys.
check 0 "info --json" -- "$TEXFORGE" info --json "$tmp/good.off"
python3 - "$tmp/out" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
assert list(j)[:2] == ["vertices", "triangles"], list(j)
assert j["vertices"] == 3 and j["triangles"] == 1 and j["boundary_loops"] == 1 and j["genus"] == [0], j
PY
[ $fail -eq 0 ] && echo "cli: all checks passed"
exit $fail

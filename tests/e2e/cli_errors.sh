#!/usr/bin/env bash
# The CLI's error rules (issue 17): usage errors (unknown command, empty, bad or out-of-range
# option values, output types) exit 2 and are refused before any input is read; errors in the
# data exit 1 and name the file (and line); text records are lines, never a token stream running
# into the next one. Every case checks the exit status and that the first stderr line is the
# error naming the option / argument / file. Small inputs only: the whole script takes ~1 s.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
spot="$TEXFORGE_SOURCE_DIR/data/spot/spot.obj"

# expect RC PATTERN -- command...: exit RC; the first stderr line is "texforge: error: ..." and
# contains PATTERN (fixed string); exactly one error line; nothing on stdout.
expect() {
  local want=$1 pattern=$2; shift 3
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local first
  first=$(head -n 1 "$tmp/err")
  if [ $rc -ne "$want" ]; then echo "FAIL: $*: exit $rc, want $want: $(cat "$tmp/err")"; fail=1; return; fi
  case "$first" in
    "texforge: error: "*"$pattern"*) ;;
    *) echo "FAIL: $*: first stderr line does not name '$pattern':"; cat "$tmp/err"; fail=1; return ;;
  esac
  [ "$(grep -c '^texforge: error: ' "$tmp/err")" -eq 1 ] || { echo "FAIL: $*: several error lines"; cat "$tmp/err"; fail=1; }
  [ ! -s "$tmp/out" ] || { echo "FAIL: $*: wrote to stdout"; fail=1; }
  # Data errors are one line; usage errors may add the usage hint.
  [ "$want" -ne 1 ] || [ "$(wc -l <"$tmp/err")" -eq 1 ] || { echo "FAIL: $*: not one line"; cat "$tmp/err"; fail=1; }
}

# --- Usage errors: exit 2 ---------------------------------------------------------------------
expect 2 "unknown command 'frobnicate' (commands: info, convert" -- "$TEXFORGE" frobnicate x.obj
expect 2 "info: empty value for argument" -- "$TEXFORGE" info ""
expect 2 "convert: empty value for option --output" -- "$TEXFORGE" convert "$spot" -o ""
expect 2 "bake: empty value for option --low" -- "$TEXFORGE" bake --high "$spot" --low "" -o "$tmp/maps"
# Option values are checked before any input is read: the inputs here do not even exist.
expect 2 "--samples" -- "$TEXFORGE" bake --high "$tmp/none.obj" --low "$tmp/none.obj" -o "$tmp/maps" --samples 3
expect 2 "--ao-rays" -- "$TEXFORGE" bake --high "$tmp/none.obj" --low "$tmp/none.obj" -o "$tmp/maps" --ao-rays 0
expect 2 "--maps" -- "$TEXFORGE" bake --high "$tmp/none.obj" --low "$tmp/none.obj" -o "$tmp/maps" --maps normal,shiny
expect 2 "$tmp/x.stl: a baked mesh is written as .glb" -- "$TEXFORGE" bake --high "$tmp/none.obj" --low "$tmp/none.obj" -o "$tmp/x.stl"
expect 2 "--resolution" -- "$TEXFORGE" bake --high "$tmp/none.obj" --low "$tmp/none.obj" -o "$tmp/maps" --resolution 0
# ... and with real inputs, nothing runs first (a low without UVs would be unwrapped).
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' >"$tmp/tet.obj"
expect 2 "--samples" -- "$TEXFORGE" bake --high "$tmp/tet.obj" --low "$tmp/tet.obj" -o "$tmp/maps" --samples 3
grep -q "unwrapped" "$tmp/err" && { echo "FAIL: bake --samples 3 unwrapped before refusing"; fail=1; }
[ ! -e "$tmp/maps" ] || { echo "FAIL: bake --samples 3 created $tmp/maps"; fail=1; }
expect 2 "$tmp/out.xyz: unknown output extension" -- "$TEXFORGE" convert "$tmp/tet.obj" -o "$tmp/out.xyz"
expect 2 "$tmp/r.obj: render writes an 8-bit image" -- "$TEXFORGE" render "$tmp/none.obj" -o "$tmp/r.obj"
expect 2 "--threads" -- "$TEXFORGE" info "$tmp/tet.obj" --threads -1
"$TEXFORGE" --help >"$tmp/help" 2>&1
grep -q "Exit status: 0 success; 1 an error in the data or files" "$tmp/help" || { echo "FAIL: --help lacks the exit status rule"; fail=1; }

# --- Data errors: exit 1, naming the file and line ---------------------------------------------
H='ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
printf "${H}0 0 0\n1 0\n0 1 0\n3 0 1 2\n" >"$tmp/short.ply"
expect 1 "$tmp/short.ply:11: 'vertex' element 1 has too few values on its line (2, expected 3)" -- "$TEXFORGE" info "$tmp/short.ply"
printf "${H}0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n" >"$tmp/long.ply"
expect 1 "$tmp/long.ply:11: 'vertex' element 1 has too many values" -- "$TEXFORGE" info "$tmp/long.ply"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt nan 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n' >"$tmp/vtnan.obj"
expect 1 "$tmp/vtnan.obj: texture coordinate 0 has a non-finite value" -- "$TEXFORGE" info "$tmp/vtnan.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n' >"$tmp/line.obj"
expect 1 "$tmp/line.obj: none of its 1 faces has 3 or more vertices" -- "$TEXFORGE" info "$tmp/line.obj"
expect 1 "$tmp/none.obj" -- "$TEXFORGE" info "$tmp/none.obj"
# A face-label file is one label per line.
printf '1\n2 3\n4\n5\n' >"$tmp/labels.txt"
expect 1 "$tmp/labels.txt:2: expected one face label per line" -- "$TEXFORGE" unwrap "$tmp/tet.obj" --labels "$tmp/labels.txt" -o "$tmp/u.obj"
[ ! -e "$tmp/u.obj" ] || { echo "FAIL: unwrap left $tmp/u.obj"; fail=1; }

# --- PLY triangle strips are read (Stanford-era scans) -------------------------------------------
printf 'ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n8 0 1 2 3 -1 3 1 4\n' >"$tmp/strips.ply"
if "$TEXFORGE" info --json "$tmp/strips.ply" >"$tmp/strips.json" 2>"$tmp/err"; then
  grep -q '"triangles": 3,' "$tmp/strips.json" || { echo "FAIL: tristrips: $(head -c 300 "$tmp/strips.json")"; fail=1; }
else
  echo "FAIL: tristrips: $(cat "$tmp/err")"; fail=1
fi

[ $fail -eq 0 ] && echo "cli_errors: all checks passed"
exit $fail

#!/usr/bin/env bash
# texforge unwrap / stats on the bundled sample (no shared data needed): every output format, the
# report's contract (zero flips, overlaps, mirrored faces; UVs in the unit square), the layout
# and checker outputs, the label-file segments, and bad input (one-line error, no output left).
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
spot="$TEXFORGE_SOURCE_DIR/data/spot/spot.obj"
json_get() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

for ext in obj ply glb gltf; do
  if ! "$TEXFORGE" unwrap "$spot" -o "$tmp/u.$ext" --report "$tmp/r_$ext.json" -q 2>"$tmp/err"; then
    echo "FAIL: unwrap -> $ext: $(cat "$tmp/err")"; fail=1; continue
  fi
  # The written file carries the atlas: stats on it agrees with the report (same UVs).
  "$TEXFORGE" stats "$tmp/u.$ext" --json >"$tmp/s.json" 2>"$tmp/err" || { echo "FAIL: stats $ext: $(cat "$tmp/err")"; fail=1; continue; }
  for key in flipped mirrored_faces overlap_texels; do
    v=$(json_get "$tmp/s.json" "d['$key']")
    [ "$v" = 0 ] || { echo "FAIL: $ext: $key = $v"; fail=1; }
  done
  [ "$(json_get "$tmp/s.json" "d['uv_in_unit_square']")" = True ] || { echo "FAIL: $ext: UVs outside [0,1]^2"; fail=1; }
  python3 - "$tmp/r_$ext.json" "$tmp/s.json" <<'PY' || fail=1
import json, sys
r, s = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
d = r["distortion"]
assert r["charts"] == s["charts"] == d["charts"], (r["charts"], s["charts"])
for k in ("angle_rms_deg", "l2_stretch"):
    assert abs(d[k] - s[k]) <= 1e-5 * max(1, abs(s[k])), (k, d[k], s[k])
assert d["angle_rms_deg"] < 1.5 and d["l2_stretch"] < 1.01, d
assert len(d["per_chart"]) == d["charts"]
assert set(r["seconds"]) >= {"charts", "flatten", "pack", "total"}
PY
done

# Checker texture and layout picture.
"$TEXFORGE" unwrap "$spot" -o "$tmp/c.obj" --checker 8 --layout "$tmp/layout.png" -q || { echo "FAIL: checker/layout"; fail=1; }
[ -s "$tmp/layout.png" ] || { echo "FAIL: no layout.png"; fail=1; }
grep -q "^map_Kd " "$tmp/c.mtl" || { echo "FAIL: checker not in the MTL"; fail=1; }
ls "$tmp"/c_tex*.png >/dev/null 2>&1 || { echo "FAIL: checker PNG not written"; fail=1; }

# Every method gives a valid atlas.
for m in abf linear-abf lscm dcp authalic harmonic tutte floater mean-value stretch arap slim planar; do
  "$TEXFORGE" unwrap "$spot" -o "$tmp/m.obj" --method "$m" --json -q >"$tmp/m.json" 2>"$tmp/err" || { echo "FAIL: method $m: $(cat "$tmp/err")"; fail=1; continue; }
  for key in flipped mirrored_faces overlap_texels; do
    v=$(json_get "$tmp/m.json" "d['distortion']['$key']")
    [ "$v" = 0 ] || { echo "FAIL: method $m: $key = $v"; fail=1; }
  done
done

# Segments from a label file: no chart mixes two labels (checked on the per-chart report).
python3 - "$spot" "$tmp/labels.txt" <<'PY'
import sys
v, f = [], []
for line in open(sys.argv[1]):
    if line.startswith("v "): v.append([float(x) for x in line.split()[1:4]])
    elif line.startswith("f "):
        ids = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
        for k in range(1, len(ids) - 1): f.append([ids[0], ids[k], ids[k + 1]])
with open(sys.argv[2], "w") as out:
    for t in f:
        c = [sum(v[i][k] for i in t) / 3 for k in range(3)]
        out.write("%d\n" % ((c[0] > 0) + 2 * (c[1] > 0.2)))
PY
"$TEXFORGE" unwrap "$spot" -o "$tmp/seg.ply" --labels "$tmp/labels.txt" --report "$tmp/seg.json" -q 2>"$tmp/err" || { echo "FAIL: labels: $(cat "$tmp/err")"; fail=1; }
python3 - "$tmp/seg.json" <<'PY' || fail=1
import json, sys
d = json.load(open(sys.argv[1]))["distortion"]
segs = [c["segment"] for c in d["per_chart"]]
assert all(s >= 0 for s in segs), "chart without a segment"
assert len(set(segs)) == 4, sorted(set(segs))
assert d["flipped"] == 0 and d["overlap_texels"] == 0
# Few charts per segment (issue 16: the automatic mode's limit made 44 islands here; the default
# 4-degree / 1.25-stretch segment limits give 16) at an even texel density (one chart per part, no
# stretch limit, gives 6 charts at L2 stretch 3.36: the legs shrunk many times over).
assert d["charts"] <= 20, d["charts"]
assert d["l2_stretch"] <= 1.25, d["l2_stretch"]
PY
"$TEXFORGE" unwrap "$spot" -o "$tmp/seg1.ply" --labels "$tmp/labels.txt" --segment-max-stretch 0 --segment-max-angle-rms 0 \
  --report "$tmp/seg1.json" -q 2>"$tmp/err" || { echo "FAIL: labels, no limits: $(cat "$tmp/err")"; fail=1; }
python3 -c "import json,sys; d=json.load(open('$tmp/seg1.json'))['distortion']; sys.exit(0 if d['charts'] <= 8 and d['flipped'] == 0 and d['overlap_texels'] == 0 else 1)" ||
  { echo "FAIL: no segment limits should give <= 8 valid charts"; fail=1; }
# The layout picture is RGBA (PNG colour type 6) unless --layout-opaque (RGB, type 2).
"$TEXFORGE" unwrap "$spot" -o "$tmp/seg2.obj" --labels "$tmp/labels.txt" --layout "$tmp/seg.png" --layout-size 256 -q || { echo "FAIL: segments layout"; fail=1; }
"$TEXFORGE" unwrap "$spot" -o "$tmp/seg3.obj" --labels "$tmp/labels.txt" --layout "$tmp/seg_opaque.png" --layout-size 256 --layout-opaque -q || { echo "FAIL: opaque layout"; fail=1; }
python3 - "$tmp/seg.png" "$tmp/seg_opaque.png" <<'PY' || fail=1
import sys
t = [open(p, "rb").read(26)[25] for p in sys.argv[1:3]]
assert t == [6, 2], t
PY

# Bad input: one-line error naming the file, exit 1, no output left.
check_error() {  # WHAT PATTERN [RC] -- command...: RC 1 (bad data, default) or 2 (bad option)
  local what=$1 pattern=$2 want=1; shift 2
  if [ "$1" != -- ]; then want=$1; shift; fi
  shift
  rm -f "$tmp/bad_out.obj"
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  [ $rc -eq "$want" ] || { echo "FAIL: $what: exit $rc"; cat "$tmp/err"; fail=1; }
  # Exactly one error line (warnings about the input may come before it).
  [ "$(grep -c '^texforge: error: ' "$tmp/err")" -eq 1 ] && grep -q "^texforge: error: .*$pattern" "$tmp/err" \
    || { echo "FAIL: $what: $(cat "$tmp/err")"; fail=1; }
  [ ! -e "$tmp/bad_out.obj" ] || { echo "FAIL: $what left an output"; fail=1; }
}
printf 'v 0 0 0\nv 1 0 0\n' >"$tmp/nofaces.obj"
check_error "no faces" "nofaces.obj: mesh has no triangles" -- "$TEXFORGE" unwrap "$tmp/nofaces.obj" -o "$tmp/bad_out.obj"
check_error "unknown method" "unknown --method 'magic'" 2 -- "$TEXFORGE" unwrap "$spot" -o "$tmp/bad_out.obj" --method magic
printf '1\n2\n' >"$tmp/short.txt"
check_error "label count" "short.txt: 2 labels for" -- "$TEXFORGE" unwrap "$spot" -o "$tmp/bad_out.obj" --labels "$tmp/short.txt"
printf '1\nx\n' >"$tmp/word.txt"
check_error "label syntax" "word.txt:2: expected an integer" -- "$TEXFORGE" unwrap "$spot" -o "$tmp/bad_out.obj" --labels "$tmp/word.txt"
check_error "stats without uv" "no UVs" -- "$TEXFORGE" stats "$tmp/nofaces.obj"
exit $fail

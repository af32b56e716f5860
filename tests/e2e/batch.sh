#!/usr/bin/env bash
# texforge batch end to end on small jobs texforge makes itself: unwraps of data/spot and two
# generated meshes (one with a layout picture), a capture of an 8-frame turntable of spot, a bake
# and a morph of a 192-triangle sphere, and one broken job (a missing mesh). Checks: the broken job is reported (log + report only) and the rest
# finish; outputs byte-identical between --jobs 1 and --jobs 2; a rerun skips every finished job; a
# changed option or input reruns only that job; malformed manifests are one-line errors naming the
# manifest and line, and run nothing.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/common.sh"

m="$tmp/m"
mkdir -p "$m/meshes"
cp "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" "$m/meshes/spot.obj"
"$py" - "$m/meshes" <<'PY'
import math, sys
d = sys.argv[1]
# A closed 12x8 UV sphere and a 6x6 grid of quads: tiny meshes that unwrap in milliseconds.
with open(f"{d}/sphere.obj", "w") as f:
    n, k = 12, 8
    f.write("v 0 1 0\n")
    for i in range(1, k):
        t = math.pi * i / k
        for j in range(n):
            p = 2 * math.pi * j / n
            f.write(f"v {math.sin(t) * math.cos(p):.6f} {math.cos(t):.6f} {math.sin(t) * math.sin(p):.6f}\n")
    f.write("v 0 -1 0\n")
    ring = lambda i, j: 2 + (i - 1) * n + j % n
    for j in range(n): f.write(f"f 1 {ring(1, j + 1)} {ring(1, j)}\n")
    for i in range(1, k - 1):
        for j in range(n):
            a, b, c, e = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
            f.write(f"f {a} {b} {c}\nf {a} {c} {e}\n")
    last = 2 + (k - 1) * n
    for j in range(n): f.write(f"f {last} {ring(k - 1, j)} {ring(k - 1, j + 1)}\n")
with open(f"{d}/grid.obj", "w") as f:
    for y in range(7):
        for x in range(7): f.write(f"v {x} {0.1 * (x * y % 3)} {y}\n")
    for y in range(6):
        for x in range(6):
            a = y * 7 + x + 1
            f.write(f"f {a} {a + 7} {a + 8}\nf {a} {a + 8} {a + 1}\n")
PY
"$TEXFORGE" render "$TEXFORGE_SOURCE_DIR/data/spot/spot.obj" --turntable 8 --size 128x128 --frames "$m/turntable" -q || { echo "FAIL: render --frames"; exit 1; }

cat >"$m/jobs.jsonl" <<'EOF'
{"id": "spot", "command": "unwrap", "inputs": {"input": "meshes/spot.obj"}, "options": {"resolution": 256}}
{"id": "sphere", "command": "unwrap", "inputs": {"input": "meshes/sphere.obj"}, "options": {"resolution": 128, "checker": "8"}, "output": "sphere.glb"}

{"id": "grid", "command": "unwrap", "inputs": {"input": "meshes/grid.obj"}, "options": {"resolution": 128, "method": "abf"}, "outputs": {"layout": "layout.png"}, "output": "grid.obj"}
{"id": "spot-planar", "command": "unwrap", "inputs": {"input": "meshes/spot.obj"}, "options": {"resolution": 128, "method": "planar", "padding": 1}}
{"id": "capture", "command": "capture", "inputs": {"cameras": "turntable/cameras.json", "images": "turntable/images", "masks": "turntable/masks"}, "options": {"grid": 40, "faces": 400, "resolution": 128}}
{"id": "bake", "command": "bake", "inputs": {"high": "meshes/sphere.obj", "low": "meshes/sphere.obj"}, "options": {"resolution": 32, "maps": "normal"}}
{"id": "morph", "command": "morph", "inputs": {"scan": "meshes/sphere.obj"}, "options": {"faces": 100, "resolution": 32, "preview-views": 0, "no-high": true}}
{"id": "broken", "command": "unwrap", "inputs": {"input": "meshes/missing.obj"}, "options": {"resolution": 128}}
EOF

# status ID REPORT -> the job's status in a batch --report
status() { "$py" -c "import json,sys; r=json.load(open(sys.argv[1])); print({j['id']: j['status'] for j in r['results']}[sys.argv[2]])" "$2" "$1"; }
statuses() { "$py" -c "import json,sys; r=json.load(open(sys.argv[1])); print(' '.join(j['id'] + '=' + j['status'] for j in r['results']))" "$1"; }

"$TEXFORGE" batch "$m/jobs.jsonl" -o "$tmp/out1" --jobs 1 --report "$tmp/r1.json" >"$tmp/table1" 2>"$tmp/err1"
rc=$?
[ $rc = 1 ] || die "batch with a broken job: exit $rc, want 1 ($(cat "$tmp/err1"))"
[ "$(statuses "$tmp/r1.json")" = "spot=ok sphere=ok grid=ok spot-planar=ok capture=ok bake=ok morph=ok broken=failed" ] \
  || die "first run: $(statuses "$tmp/r1.json")"
grep -q "^8 jobs: 7 ok, 1 failed, 0 skipped" "$tmp/table1" || die "summary: $(tail -1 "$tmp/table1")"
grep -q "^broken .*failed .*missing.obj" "$tmp/table1" || die "table lacks the broken job's error: $(cat "$tmp/table1")"
# The broken job: its log and report only, the error naming the missing file.
[ "$(ls -A "$tmp/out1/broken" | tr '\n' ' ')" = "log.txt report.json " ] || die "broken job left: $(ls -A "$tmp/out1/broken")"
grep -q "texforge: error: .*missing.obj" "$tmp/out1/broken/log.txt" || die "broken log: $(cat "$tmp/out1/broken/log.txt")"
# The jobs' warnings (spot.obj without its spot.mtl) go to their logs, not to batch's stderr.
grep -q "texforge: warning: .*spot.mtl" "$tmp/out1/spot/log.txt" || die "spot log lacks the warning: $(cat "$tmp/out1/spot/log.txt")"
! grep -q "texforge: " "$tmp/err1" || die "job diagnostics on batch's stderr: $(cat "$tmp/err1")"
"$py" - "$tmp/out1" <<'PY' || fail=1
import json, os, sys
out = sys.argv[1]
b = json.load(open(f"{out}/broken/report.json"))
ok = b["status"] == "failed" and b["exit_code"] != 0 and "missing.obj" in b["error"]
for job, main in [("spot", "model.glb"), ("sphere", "sphere.glb"), ("grid", "grid.obj"), ("capture", "model.glb"),
                  ("bake", "maps/normal.png"), ("morph", "low.glb")]:
    r = json.load(open(f"{out}/{job}/report.json"))
    ok &= r["status"] == "ok" and r["exit_code"] == 0 and len(r["input_hash"]) == 64 and os.path.getsize(f"{out}/{job}/{main}") > 0
    ok &= main in r["files"] and r["command_report"] is not None and r["seconds"] > 0
    ok &= not os.path.exists(f"{out}/{job}/.command-report.json")
    if not ok: print(f"FAIL: job {job}: {json.dumps(r)[:400]}"); break
c = json.load(open(f"{out}/capture/report.json"))["command_report"]
ok &= c["faces"]["final"] <= 400 and c["views"] == 8
ok &= os.path.getsize(f"{out}/grid/layout.png") > 0
# morph.json (written by the command into its folder) names the final folder, not the temporary one.
m = json.load(open(f"{out}/morph/morph.json"))
ok &= m["output"] == f"{out}/morph" and ".tmp-" not in open(f"{out}/morph/morph.json").read()
# No temporary folders left behind.
ok &= not [d for d in os.listdir(out) if d.startswith(".")]
if not ok: print("FAIL: first run outputs", sorted(os.listdir(out)))
sys.exit(0 if ok else 1)
PY

# Two workers: the same output bytes (everything but the logs and JSON reports, which hold times:
# report.json, morph.json).
"$TEXFORGE" batch "$m/jobs.jsonl" -o "$tmp/out2" --jobs 2 -q >/dev/null 2>&1
(cd "$tmp/out1" && find . -type f ! -name '*.json' ! -name log.txt | sort) >"$tmp/files1"
(cd "$tmp/out2" && find . -type f ! -name '*.json' ! -name log.txt | sort) >"$tmp/files2"
cmp -s "$tmp/files1" "$tmp/files2" || die "--jobs 2 wrote other files: $(diff "$tmp/files1" "$tmp/files2" | head -5)"
[ "$(wc -l <"$tmp/files1")" -ge 6 ] || die "too few outputs: $(cat "$tmp/files1")"
while read -r f; do cmp -s "$tmp/out1/$f" "$tmp/out2/$f" || die "$f differs between --jobs 1 and --jobs 2"; done <"$tmp/files1"

# A rerun skips every finished job (the broken one runs again and fails again).
"$TEXFORGE" batch "$m/jobs.jsonl" -o "$tmp/out1" --jobs 2 --report "$tmp/r2.json" >"$tmp/table2" 2>&1
[ "$(statuses "$tmp/r2.json")" = "spot=skipped sphere=skipped grid=skipped spot-planar=skipped capture=skipped bake=skipped morph=skipped broken=failed" ] \
  || die "rerun: $(statuses "$tmp/r2.json")"
grep -q "^8 jobs: 0 ok, 1 failed, 7 skipped" "$tmp/table2" || die "rerun summary: $(tail -1 "$tmp/table2")"
"$py" -c "import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))['status'] == 'ok' else 1)" "$tmp/out1/spot/report.json" \
  || die "a skip rewrote the recorded report"

# A changed option reruns that job; changed input bytes rerun theirs; the rest stay skipped.
sed -i 's/"resolution": 128, "checker": "8"/"resolution": 64, "checker": "8"/' "$m/jobs.jsonl"
echo "# a comment changes the bytes" >>"$m/meshes/grid.obj"
grep -v '"broken"' "$m/jobs.jsonl" >"$m/fixed.jsonl"
"$TEXFORGE" batch "$m/fixed.jsonl" -o "$tmp/out1" --report "$tmp/r3.json" >"$tmp/table3" 2>&1 || die "rerun without the broken job: exit $?"
[ "$(statuses "$tmp/r3.json")" = "spot=skipped sphere=ok grid=ok spot-planar=skipped capture=skipped bake=skipped morph=skipped" ] \
  || die "changed option/input: $(statuses "$tmp/r3.json")"
"$py" -c "import json,sys; sys.exit(0 if json.load(open(sys.argv[1]))['command_report']['resolution'] == 64 else 1)" \
  "$tmp/out1/sphere/report.json" || die "sphere did not rerun at the new resolution"

# A job that fails after writing part of its output (the mesh, then the layout onto a folder)
# leaves no output, only its log and report, and its error names the job folder, not the temporary one.
echo '{"id": "half", "command": "unwrap", "inputs": {"input": "meshes/sphere.obj"}, "output": "x/m.glb", "outputs": {"layout": "x"}}' >"$m/half.jsonl"
"$TEXFORGE" batch "$m/half.jsonl" -o "$tmp/out1" >"$tmp/table4" 2>&1 && die "half-written job: exit 0"
[ "$(ls -A "$tmp/out1/half" | tr '\n' ' ')" = "log.txt report.json " ] || die "half-written job left: $(ls -A "$tmp/out1/half")"
grep -q "^half .*failed .*$tmp/out1/half/x" "$tmp/table4" || die "half-written job's error: $(cat "$tmp/table4")"
! grep -q ".tmp-" "$tmp/out1/half/log.txt" "$tmp/out1/half/report.json" || die "the temporary folder is named: $(cat "$tmp/out1/half/log.txt")"
[ -f "$tmp/out1/spot/model.glb" ] || die "a run of another manifest touched job spot"

# Malformed manifests: one line naming the manifest and line, exit 1, nothing run or created.
bad() {  # NAME PATTERN LINES...
  local name=$1 pattern=$2
  shift 2
  printf '%s\n' "$@" >"$tmp/$name.jsonl"
  "$TEXFORGE" batch "$tmp/$name.jsonl" -o "$tmp/bad_$name" >/dev/null 2>"$tmp/err"
  local rc=$?
  [ $rc = 1 ] || die "$name: exit $rc, want 1"
  [ "$(wc -l <"$tmp/err")" = 1 ] || die "$name: not one line: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || die "$name: message '$(cat "$tmp/err")' lacks '$pattern'"
  [ ! -e "$tmp/bad_$name" ] || die "$name: created the output folder"
}
ok_line='{"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}}'
bad json "json.jsonl:2: invalid JSON" "$ok_line" '{"id": "b", "command": "unwrap"'
bad command "command.jsonl:1: job 'x': unknown command 'paint'" '{"id": "x", "command": "paint"}' "$ok_line"
bad dup "dup.jsonl:3: duplicate id 'a' (first on line 1)" "$ok_line" '{"id": "b", "command": "unwrap", "inputs": {"input": "b.obj"}}' "$ok_line"
bad reserved "reserved.jsonl:1: option \"output\": batch sets this option itself" \
  '{"id": "a", "command": "unwrap", "inputs": {"input": "a.obj"}, "options": {"output": "x.glb"}}'
"$TEXFORGE" batch "$tmp/none.jsonl" -o "$tmp/x" 2>"$tmp/err" >/dev/null
[ $? = 1 ] && grep -q "none.jsonl: cannot read the manifest" "$tmp/err" || die "missing manifest: $(cat "$tmp/err")"
"$TEXFORGE" batch --help | grep -q '"command"' || die "batch --help lacks the manifest format"

[ $fail = 0 ] && echo "batch: ok"
exit $fail

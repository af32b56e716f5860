#!/usr/bin/env bash
# texforge optimize --preset web vs gltfpack and gltf-transform (issue 14), by hand, not CI.
#   bench/web_size.sh [BUILD_DIR] [OUT_DIR]      env ASSETS="product BoxTextured", TOOLS="texforge_web texforge_draco" to run fewer
# Peers from npm, installed outside the repository's package.json:
#   npm install --prefix /work/webpeers gltfpack @gltf-transform/cli      (PEERS=/work/webpeers)
# Inputs (made here when absent): the demo's captured product (scripts/demo's capture commands),
# a baked bunny (unwrap + bake normal/AO/colour of ../shared/data/meshes/bunny), the Sceaux facade
# (texforge texture on ../shared/data/mvtex/sceaux_loo_0) and the glTF sample BoxTextured.
# Each is written as a plain texforge GLB (the reference), then compressed by every tool; each
# output is validated (Khronos gltf-validator) and rendered in headless Chromium by three.js
# (GLTFLoader + MeshoptDecoder) at 8 views framed on the reference: PSNR vs the reference's render.
# Writes OUT_DIR/table.md and OUT_DIR/results.json.
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build}"
out="${2:-/tmp/texforge_web_bench}"
peers="${PEERS:-/work/webpeers}"
shared="${TEXFORGE_SHARED_DATA:-$src/../shared/data}"
tf="$build/texforge"
mkdir -p "$out/in" "$out/glb"
# three.js's Draco decoder for the render page (served from the GLB folder).
cp "$src/node_modules/three/examples/jsm/libs/draco/gltf/draco_wasm_wrapper.js" "$src/node_modules/three/examples/jsm/libs/draco/gltf/draco_decoder.wasm" "$out/glb/"
gltfpack="$peers/node_modules/.bin/gltfpack"
gltft="$peers/node_modules/.bin/gltf-transform"
[ -x "$gltfpack" ] && [ -x "$gltft" ] || { echo "install the peers: npm install --prefix $peers gltfpack @gltf-transform/cli"; exit 1; }
"$src/node_modules/.bin/esbuild" "$src/bench/web/render_page.js" --bundle --format=iife --outfile="$out/bundle.js" --log-level=warning \
  --define:import.meta.url=document.baseURI  # DRACOLoader resolves its default paths against import.meta.url

# --- inputs ---
want() { [ -z "${ASSETS:-}" ] || [[ " $ASSETS " == *" $1 "* ]]; }
inputs=()
if want product && [ ! -f "$out/in/product.glb" ]; then
  "$tf" render "$src/data/spot/spot.obj" --turntable 12 --elevation 10,40 --size 640x480 --background 0,0,0 \
    --frames "$out/in/turntable" -q
  "$tf" capture --cameras "$out/in/turntable/cameras.json" --images "$out/in/turntable/images" \
    --masks "$out/in/turntable/masks" -o "$out/in/product.glb" -q
fi
inputs+=("product:$out/in/product.glb")
if want bunny_baked && [ -f "$shared/meshes/bunny/bunny.off" ]; then
  if [ ! -f "$out/in/bunny_baked.glb" ]; then
    "$tf" unwrap "$shared/meshes/bunny/bunny.off" -o "$out/in/bunny_low.obj" -q
    "$tf" bake --high "$shared/meshes/bunny/bunny.off" --low "$out/in/bunny_low.obj" --maps normal,ao --resolution 1024 \
      --ao-rays 8 -o "$out/in/bunny_baked.glb" -q
  fi
  inputs+=("bunny_baked:$out/in/bunny_baked.glb")
fi
if want sceaux && [ -f "$shared/mvtex/sceaux_loo_0/mesh.obj" ]; then
  if [ ! -f "$out/in/sceaux.glb" ]; then
    "$tf" texture "$shared/mvtex/sceaux_loo_0/mesh.obj" --cameras "$shared/mvtex/sceaux_loo_0/par.txt" \
      --images "$shared/mvtex/sceaux_loo_0/images" -o "$out/in/sceaux.glb" -q || echo "note: sceaux texture failed"
  fi
  [ -f "$out/in/sceaux.glb" ] && inputs+=("sceaux:$out/in/sceaux.glb")
fi
[ -f "$shared/gltf/BoxTextured/glTF-Binary/BoxTextured.glb" ] && inputs+=("BoxTextured:$shared/gltf/BoxTextured/glTF-Binary/BoxTextured.glb")

# --- tools ---
results="$out/results.json"
echo "{" >"$results"
first=1
for entry in "${inputs[@]}"; do
  name="${entry%%:*}" in="${entry#*:}"
  want "$name" || continue  # ASSETS="product BoxTextured": only these (default: all)
  ref="$out/glb/${name}_ref.glb"
  cp "$in" "$ref"
  declare -A cmd=(
    [texforge_web]="$tf optimize $ref -o $out/glb/${name}_texforge_web.glb -q --report $out/glb/${name}_texforge_web.json"
    [texforge_draco]="$tf optimize $ref -o $out/glb/${name}_texforge_draco.glb -q --geometry draco --report $out/glb/${name}_texforge_draco.json"
    [gltfpack_cc]="$gltfpack -i $ref -o $out/glb/${name}_gltfpack_cc.glb -cc"
    [gltf_transform]="$gltft optimize $ref $out/glb/${name}_gltf_transform.glb --compress meshopt"
    [gltf_transform_webp]="$gltft optimize $ref $out/glb/${name}_gltf_transform_webp.glb --compress meshopt --texture-compress webp"
  )
  files=()
  # gltfpack -tw (WebP) is not in the npm build ("node.js builds do not support WebP"): not run.
  for tool in ${TOOLS:-texforge_web texforge_draco gltfpack_cc gltf_transform gltf_transform_webp}; do
    f="$out/glb/${name}_${tool}.glb"
    rm -f "$f"
    if ! ${cmd[$tool]} >"$out/glb/${name}_${tool}.log" 2>&1; then echo "note: $tool failed on $name: $(tail -1 "$out/glb/${name}_${tool}.log")"; continue; fi
    node "$src/tests/e2e/gltf_validate.mjs" "$f" | head -1 >"$out/glb/${name}_${tool}.valid" || true
    files+=("$f")
  done
  NODE_PATH="$src/node_modules" node "$src/bench/web/render.mjs" "$out/bundle.js" "$out/glb" "$ref" "${files[@]}" >"$out/glb/${name}_psnr.json"
  [ $first = 1 ] || echo "," >>"$results"
  first=0
  python3 - "$name" "$ref" "$out/glb" "${files[@]}" >>"$results" <<'PY'
import json, os, sys
name, ref, d, files = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
ps = json.load(open(os.path.join(d, name + "_psnr.json")))
rows = {"reference_bytes": os.path.getsize(ref), "tools": {}}
for f in files:
    b = os.path.basename(f)
    tool = b[len(name) + 1:-4]
    v = open(f[:-4] + ".valid").read().strip()
    p = ps.get(b, {})
    rows["tools"][tool] = {"bytes": os.path.getsize(f), "psnr_mean": p.get("psnr_mean"), "psnr_min": p.get("psnr_min"),
                           "error": p.get("error"), "validator": v.split(": ", 1)[-1]}
if "_console_errors" in ps: rows["console_errors"] = ps["_console_errors"][:5]
print(json.dumps(name) + ": " + json.dumps(rows, indent=1))
PY
done
echo "}" >>"$results"
python3 - "$results" >"$out/table.md" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print("| asset | reference | tool | size | % of ref | PSNR mean / min (dB) | validator |")
print("|---|---:|---|---:|---:|---|---|")
for name, row in r.items():
    for tool, t in row["tools"].items():
        if t["psnr_mean"] is not None: p = "%.2f / %.2f" % (t["psnr_mean"], t["psnr_min"])
        elif t["psnr_min"] is not None: p = "inf / %.2f (views pixel-identical)" % t["psnr_min"]
        else: p = "n/a (%s)" % t["error"]
        print("| %s | %.1f kB | %s | %.1f kB | %.1f%% | %s | %s |" % (name, row["reference_bytes"] / 1e3, tool, t["bytes"] / 1e3,
              100.0 * t["bytes"] / row["reference_bytes"], p, t["validator"]))
PY
cat "$out/table.md"

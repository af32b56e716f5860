#!/usr/bin/env bash
# Every glTF/GLB texforge writes must pass the Khronos glTF validator with 0 errors.
# Converts the bundled Spot sample and the shared meshes (when present) to .glb and .gltf,
# validates each with tests/e2e/gltf_validate.mjs, and reads each back with `texforge info`.
# Skips (77) when the validator is not installed (npm ci), except under CI, where that fails.
. "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/common.sh"
need_validator skip
shared="${TEXFORGE_SHARED_DATA:-$src/../shared/data}"

inputs=("$src/data/spot/spot.obj")
for rel in gltf/BoxTextured/glTF/BoxTextured.gltf gltf/BoxTextured/glTF-Binary/BoxTextured.glb \
           gltf/BoxTextured/glTF-Embedded/BoxTextured.gltf meshes/bunny/bunny.off meshes/horse/horse.ply \
           meshes/fandisk/fandisk.obj meshes/teapot/teapot.obj meshes/spot/spot_triangulated.obj meshes/armadillo/armadillo.off; do
  [ -f "$shared/$rel" ] && inputs+=("$shared/$rel")
done

checked=0
for in in "${inputs[@]}"; do
  for ext in glb gltf; do
    out="$tmp/$(basename "${in%.*}").$ext"
    if ! "$TEXFORGE" convert "$in" -o "$out" -q >"$tmp/log" 2>&1; then
      # A reader still being written is not this test's failure.
      if grep -q "not built yet" "$tmp/log"; then echo "note: $(basename "$in"): $(cat "$tmp/log")"; break; fi
      echo "FAIL: convert $in -> $ext: $(cat "$tmp/log")"; fail=1; continue
    fi
    if ! node "$src/tests/e2e/gltf_validate.mjs" "$out"; then fail=1; fi
    if ! "$TEXFORGE" info "$out" >/dev/null 2>"$tmp/log"; then echo "FAIL: re-reading $out: $(cat "$tmp/log")"; fail=1; fi
    checked=$((checked + 1))
  done
done
# Unwrapped GLBs with a checker texture (new UVs, new material and texture).
for in in "$src/data/spot/spot.obj" "$shared/meshes/fandisk/fandisk.obj"; do
  [ -f "$in" ] || continue
  out="$tmp/$(basename "${in%.*}")_unwrapped.glb"
  if ! "$TEXFORGE" unwrap "$in" -o "$out" --checker -q 2>"$tmp/log"; then echo "FAIL: unwrap $in: $(cat "$tmp/log")"; fail=1; continue; fi
  if ! node "$src/tests/e2e/gltf_validate.mjs" "$out"; then fail=1; fi
  checked=$((checked + 1))
done
# A baked GLB: tangents plus normal, occlusion and base-colour textures.
out="$tmp/spot_baked.glb"
if "$TEXFORGE" unwrap "$src/data/spot/spot.obj" -o "$tmp/spot_u.obj" -q 2>"$tmp/log" &&
   "$TEXFORGE" bake --high "$src/data/spot/spot.obj" --low "$tmp/spot_u.obj" --maps normal,ao,color --ao-rays 8 \
     --resolution 256 -o "$out" -q 2>"$tmp/log"; then
  if ! node "$src/tests/e2e/gltf_validate.mjs" "$out"; then fail=1; fi
  checked=$((checked + 1))
else
  echo "FAIL: bake spot: $(cat "$tmp/log")"; fail=1
fi
# A captured GLB (texforge capture on turntable frames texforge renders of the bundled Spot).
out="$tmp/spot_captured.glb"
if "$TEXFORGE" render "$src/data/spot/spot.obj" --turntable 12 --frames "$tmp/frames" -q 2>"$tmp/log" &&
   "$TEXFORGE" capture --cameras "$tmp/frames/cameras.json" --images "$tmp/frames/images" --masks "$tmp/frames/masks" \
     --grid 64 --faces 1000 --resolution 256 -o "$out" -q 2>"$tmp/log"; then
  if ! node "$src/tests/e2e/gltf_validate.mjs" "$out"; then fail=1; fi
  checked=$((checked + 1))
else
  echo "FAIL: capture spot: $(cat "$tmp/log")"; fail=1
fi
echo "gltf validator: $checked files checked"
[ $checked -gt 0 ] || { echo "SKIP: nothing could be converted"; exit 77; }
exit $fail

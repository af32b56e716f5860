# Sourced by the end-to-end tests: . "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/common.sh"
# Sets src (the source tree), py (Debian's python3 where present), tmp (a scratch folder removed
# on exit), fail=0 and die MESSAGE (prints FAIL: MESSAGE, sets fail=1); defines check_valid FILE
# (the Khronos glTF validator via tests/e2e/gltf_validate.mjs) once need_validator has run.
# Not a test itself: ctest globs tests/e2e/*.sh only.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
py=/usr/bin/python3
[ -x "$py" ] || py=python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
die() { echo "FAIL: $*"; fail=1; }

# need_validator skip|note: without node + gltf-validator, FAIL under CI (the setup installs
# them); elsewhere 'skip' exits 77 and 'note' goes on with check_valid doing nothing.
validate=1
need_validator() {
  if [ ! -d "$src/node_modules/gltf-validator" ] || ! command -v node >/dev/null; then
    if [ -n "${CI:-}" ]; then echo "FAIL: gltf-validator not installed (run npm ci)"; exit 1; fi
    if [ "$1" = skip ]; then echo "SKIP: gltf-validator not installed (run npm ci)"; exit 77; fi
    echo "note: gltf-validator not installed: outputs not validated"; validate=0
  fi
}
check_valid() { [ $validate = 0 ] || node "$src/tests/e2e/gltf_validate.mjs" "$1" || fail=1; }

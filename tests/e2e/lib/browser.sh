# Sourced by the browser tests (tests/e2e/*_browser.sh, viewer_look.sh):
#   . "${TEXFORGE_SOURCE_DIR:?}/tests/e2e/lib/browser.sh" [NPM_PACKAGE...]
# Checks for node, playwright-core (+ the named npm packages) and Chromium: a FAIL under CI (the
# setup installs them), a SKIP (exit 77) elsewhere. Sets src, chromium and tmp (a scratch folder
# removed on exit). Not a test itself: ctest globs tests/e2e/*.sh only.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
src="$TEXFORGE_SOURCE_DIR"
chromium="${CHROMIUM:-/usr/bin/chromium}"
missing=""
command -v node >/dev/null || missing=" node"
for pkg in playwright-core "$@"; do
  [ -d "$src/node_modules/$pkg" ] || missing="$missing $pkg (npm ci)"
done
[ -x "$chromium" ] || missing="$missing $chromium (apt-get install chromium)"
if [ -n "$missing" ]; then
  if [ -n "${CI:-}" ]; then echo "FAIL: missing$missing"; exit 1; fi
  echo "SKIP: missing$missing"; exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

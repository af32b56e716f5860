#!/usr/bin/env bash
# ctest python.module: the pytest suite of the Python module against the build tree's package.
# Exit 77 (skip) when the module was not built or pytest is not installed.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
py=/usr/bin/python3
[ -x "$py" ] || py=python3
: "${TEXFORGE_PYTHONPATH:?set by ctest: the python folder of the build tree}"
if ! compgen -G "$TEXFORGE_PYTHONPATH/texforge/_texforge*.so" >/dev/null; then
  echo "SKIP: the Python module was not built (TEXFORGE_PYTHON off)"; exit 77
fi
if ! "$py" -c 'import pytest, numpy' 2>/dev/null; then
  echo "SKIP: pytest or numpy missing (scripts/setup installs python3-pytest python3-numpy)"; exit 77
fi
export PYTHONPATH="$TEXFORGE_PYTHONPATH${PYTHONPATH:+:$PYTHONPATH}"
cd "$here"
exec "$py" -m pytest -q -p no:cacheprovider "$here"

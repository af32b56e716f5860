#!/usr/bin/env bash
# `texforge stats --json` against the reference ../shared/tools/uvmetrics.py (numpy/scipy) on the
# shared meshes with UVs and on variants with folds, mirrors and overlaps; see stats_uvmetrics.py.
# Exit 77 (skip) without shared data or without numpy/scipy in /usr/bin/python3.
set -u
: "${TEXFORGE:?}"
shared=${TEXFORGE_SHARED_DATA:-}
tool="$shared/../tools/uvmetrics.py"
if [ -z "$shared" ] || [ ! -f "$tool" ] || [ ! -d "$shared/meshes" ]; then echo "skip: no shared data or uvmetrics.py"; exit 77; fi
if ! /usr/bin/python3 -c 'import numpy, scipy' 2>/dev/null; then echo "skip: /usr/bin/python3 has no numpy/scipy"; exit 77; fi
exec /usr/bin/python3 "$(dirname "$0")/stats_uvmetrics.py" "$tool"

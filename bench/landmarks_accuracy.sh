#!/usr/bin/env bash
# Single-photo accuracy on the Max Planck bust: parallel vs perspective landmark cameras, 3 vs 6
# points with +-2 px click noise, held-out-view PSNR; a coarse head with and without --refine; the
# grazing limit and the unseen fill. Run by hand (not in CI), from a Release build configured with
# -DTEXFORGE_BENCH=ON (for build/bench/decimate):
#   bench/landmarks_accuracy.sh [OUTDIR] [TRIALS]      (env DISTS=2,4,10 COARSE_FACES=1000)
# Writes OUTDIR/results.json and prints the markdown tables of bench/RESULTS.md.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${BUILD:-$here/../build}
mesh=${MESH:-$here/../../shared/data/meshes/max-planck/decimated-max.obj}
[ -f "$mesh" ] || { echo "no $mesh (../shared/data/meshes/max-planck)"; exit 1; }
out=${1:-/tmp/texforge_landmarks_accuracy}
exec /usr/bin/python3 "$here/landmarks_accuracy.py" "$build/texforge" "$build/bench/decimate" "$mesh" "$out" "${2:-3}"

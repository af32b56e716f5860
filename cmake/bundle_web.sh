#!/usr/bin/env bash
# Bundles the viewer (web/src/main.js + three.js from node_modules) into one minified JS file.
#   bundle_web.sh ESBUILD ENTRY OUTPUT
set -euo pipefail
esbuild=$1 entry=$2 out=$3
if [ ! -x "$esbuild" ]; then
  echo "texforge: $esbuild is missing: run 'npm ci' in the source folder (scripts/setup does)" >&2
  exit 1
fi
exec "$esbuild" "$entry" --bundle --minify --format=iife --target=es2020 --legal-comments=none \
  --outfile="$out" --log-level=warning \
  --define:import.meta.url=document.baseURI  # three's DRACOLoader resolves its default decoder paths against it

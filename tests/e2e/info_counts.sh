#!/usr/bin/env bash
# See info_counts.py: texforge info --json against an independent count on every shared mesh.
exec python3 "$(dirname "$0")/info_counts.py"

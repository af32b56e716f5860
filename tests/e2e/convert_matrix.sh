#!/usr/bin/env bash
# See convert_matrix.py: every format to every format, counts/uv/geometry preserved.
exec python3 "$(dirname "$0")/convert_matrix.py"

#!/usr/bin/env bash
# The malformed-input corpus: every file in tests/malformed/<format>/ must make `texforge info`
# exit 1 with exactly one line on stderr, the one its folder's EXPECTED file gives, and nothing on
# stdout. EXPECTED lines are "NAME<TAB>REST": the message must be "texforge: error: PATH" + REST.
# `texforge convert` on the same file must leave no output file behind.
set -u
: "${TEXFORGE:?}" "${TEXFORGE_SOURCE_DIR:?}"
root="$TEXFORGE_SOURCE_DIR/tests/malformed"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0 count=0
for expected in "$root"/*/EXPECTED; do
  dir=$(dirname "$expected")
  # Every file in the folder must be listed, so nothing in the corpus goes unchecked.
  for f in "$dir"/*; do
    name=$(basename "$f")
    [ "$name" = EXPECTED ] && continue
    grep -q "^${name}	" "$expected" || { echo "FAIL: $f is not listed in $expected"; fail=1; }
  done
  while IFS=$'\t' read -r name rest; do
    [ -z "$name" ] && continue
    file="$dir/$name"
    count=$((count + 1))
    timeout 20 "$TEXFORGE" info "$file" >"$tmp/out" 2>"$tmp/err"
    rc=$?
    want="texforge: error: $file$rest"
    if [ $rc -ne 1 ]; then echo "FAIL: $file: exit $rc (want 1)"; cat "$tmp/err"; fail=1; continue; fi
    if [ "$(wc -l <"$tmp/err")" -ne 1 ]; then echo "FAIL: $file: stderr is not one line:"; cat "$tmp/err"; fail=1; continue; fi
    if [ "$(cat "$tmp/err")" != "$want" ]; then
      echo "FAIL: $file"; echo "  got:  $(cat "$tmp/err")"; echo "  want: $want"; fail=1; continue
    fi
    if [ -s "$tmp/out" ]; then echo "FAIL: $file: wrote to stdout"; fail=1; continue; fi
    timeout 20 "$TEXFORGE" convert "$file" -o "$tmp/converted.ply" >/dev/null 2>&1
    rc=$?
    if [ $rc -ne 1 ] || [ -n "$(ls -A "$tmp" | grep -v '^out$\|^err$')" ]; then
      echo "FAIL: $file: convert exit $rc or left files: $(ls "$tmp")"; fail=1
    fi
  done <"$expected"
done
echo "malformed corpus: $count files checked"
[ $count -gt 0 ] || { echo "FAIL: empty corpus"; exit 1; }
exit $fail

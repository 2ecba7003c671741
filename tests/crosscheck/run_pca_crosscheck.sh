#!/usr/bin/env bash
# Runs keypose on the built-in example (every pose space) and on a shared dance with frozen
# frames, and checks the reduction numbers against an independent numpy implementation.
# Usage: run_pca_crosscheck.sh KEYPOSE_BINARY SOURCE_DIR
set -euo pipefail
cli=$1
src=$2
check="$src/tests/crosscheck/pca_crosscheck.py"
py=$(command -v /usr/bin/python3 || command -v python3)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$cli" demo --out "$tmp/demo" --duration-s 40 >/dev/null
for pose in heading relative world; do
  "$cli" analyze "$tmp/demo/input" --pose "$pose" --out "$tmp/$pose" >/dev/null
  "$py" "$check" "$tmp/$pose" "$tmp/demo/input"
done

data=${KEYPOSE_TEST_DATA:-$src/../shared/data}
dance="$data/dance/DANCE_C_4"
if [ -d "$dance" ]; then
  "$cli" analyze "$dance" --dim 4 --out "$tmp/c4" >/dev/null
  "$py" "$check" "$tmp/c4" "$dance"
else
  echo "SKIPPED: shared dance $dance not found (set KEYPOSE_TEST_DATA or lay out ../shared/data)"
fi

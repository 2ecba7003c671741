#!/usr/bin/env bash
# Writes a report with the CLI, then checks it in headless Chromium (report.test.mjs).
# Usage: run_report_test.sh demo|shared KEYPOSE_BINARY SOURCE_DIR [ARTIFACT_DIR]
#   demo    `keypose demo --out TMP` (the built-in example)
#   shared  `keypose analyze DANCE --out TMP` on a shared dance ($KEYPOSE_TEST_DATA, else
#           SOURCE_DIR/../shared/data; dance/DANCE_W_1, or $KEYPOSE_TEST_DANCE: a folder name
#           under dance/)
# Screenshots go to ARTIFACT_DIR (default SOURCE_DIR/build/test-artifacts/report/<case>).
# Prints "SKIPPED: <why>" and exits 0 when Node.js, Chromium or playwright-core is missing, or the
# shared dance is absent: ctest reports the test as skipped (tests/CMakeLists.txt).
set -euo pipefail
case_name=$1
cli=$2
src=$3
artifacts=${4:-$src/build/test-artifacts/report/$case_name}

if ! command -v node >/dev/null 2>&1; then
  echo "SKIPPED: no Node.js (scripts/install-deps installs Debian's nodejs)"; exit 0
fi
# The test itself says why it cannot run (no Chromium, no playwright-core) before anything else.
why=$(node "$src/tests/browser/report.test.mjs" --why-not)
if [ -n "$why" ]; then echo "SKIPPED: $why"; exit 0; fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

case "$case_name" in
  demo)
    "$cli" demo --out "$tmp/out" >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
    ;;
  shared)
    data=${KEYPOSE_TEST_DATA:-$src/../shared/data}
    dance="$data/dance/${KEYPOSE_TEST_DANCE:-DANCE_W_1}"
    if [ ! -d "$dance" ]; then
      echo "SKIPPED: shared dance $dance not found (set KEYPOSE_TEST_DATA or lay out ../shared/data)"
      exit 0
    fi
    "$cli" analyze "$dance" --out "$tmp/out" >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
    ;;
  *)
    echo "run_report_test.sh: unknown case '$case_name' (demo or shared)" >&2; exit 1
    ;;
esac

if [ ! -f "$tmp/out/report.html" ]; then
  echo "FAIL: keypose wrote no report.html (files: $(ls "$tmp/out" | tr '\n' ' '))" >&2
  exit 1
fi
node --test-reporter=spec "$src/tests/browser/report.test.mjs" "$tmp/out/report.html" \
  --name "$case_name" --artifacts "$artifacts" --result "$tmp/out/result.json" --expect-audio

#!/usr/bin/env bash
# Builds a study from two built-in examples with the CLI, serves it on a free loopback port, and
# drives the participant's page in headless Chromium (study.test.mjs); then stops the server with
# SIGTERM and checks that it exits 0 and that the votes the page gave are in the database.
# Usage: run_study_test.sh KEYPOSE_BINARY SOURCE_DIR
# Prints "SKIPPED: <why>" and exits 0 when Node.js, Chromium or playwright-core is missing.
set -euo pipefail
cli=$1
src=$2

if ! command -v node >/dev/null 2>&1; then
  echo "SKIPPED: no Node.js (scripts/install-deps installs Debian's nodejs)"; exit 0
fi
why=$(node "$src/tests/browser/study.test.mjs" --why-not)
if [ -n "$why" ]; then echo "SKIPPED: $why"; exit 0; fi

tmp=$(mktemp -d)
server=""
cleanup() {
  if [ -n "$server" ] && kill -0 "$server" 2>/dev/null; then kill -TERM "$server"; wait "$server" || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT

"$cli" demo --out "$tmp/a" >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
"$cli" demo --out "$tmp/b" --seed 9 >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
"$cli" study create --out "$tmp/study/STUDY.json" "$tmp/a" "$tmp/b" >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }

"$cli" study serve "$tmp/study/STUDY.json" --db "$tmp/votes.sqlite" --port 0 >"$tmp/serve.log" 2>&1 &
server=$!
for _ in $(seq 100); do
  grep -q '^serving' "$tmp/serve.log" && break
  kill -0 "$server" 2>/dev/null || { cat "$tmp/serve.log"; echo "FAIL: the server did not start" >&2; exit 1; }
  sleep 0.1
done
url=$(grep -o 'http://127\.0\.0\.1:[0-9]*' "$tmp/serve.log" | head -1)
[ -n "$url" ] || { cat "$tmp/serve.log"; echo "FAIL: no address printed" >&2; exit 1; }

node --test-reporter=spec "$src/tests/browser/study.test.mjs" "$url"

kill -TERM "$server"
status=0
wait "$server" || status=$?
server=""
if [ "$status" -ne 0 ]; then cat "$tmp/serve.log"; echo "FAIL: SIGTERM: exit $status, expected 0" >&2; exit 1; fi
grep -q '^stopped  1 participants, 2 votes' "$tmp/serve.log" || {
  cat "$tmp/serve.log"; echo "FAIL: expected 1 participant and 2 votes in the database" >&2; exit 1; }
"$cli" study results --db "$tmp/votes.sqlite" --study "$tmp/study/STUDY.json"
echo "PASS: study page, resume, votes stored, clean SIGTERM"

#!/usr/bin/env bash
# The study's participant page in headless Chromium on a study of two dances built with the CLI
# (4 trials per participant). `flow` (the default): a participant's whole study (study.test.mjs),
# with the server killed and restarted in the middle: study.test.mjs serves it (`keypose study
# serve`, SIGKILLed after the second trial and restarted on the same port, then stopped with
# SIGTERM), and the database is checked with `keypose study results`: one participant, every
# trial answered once, the choices the page made. `controls`: every control of every trial page
# in shuffled orders, the labels checked against the drawn figures and the stored votes against
# the figures chosen (study_controls.test.mjs).
# Usage: run_study_test.sh demo|shared KEYPOSE_BINARY SOURCE_DIR [flow|controls]
#   demo    two built-in examples (`keypose demo`, seeds 1 and 9)
#   shared  two shared dances analysed (`keypose analyze`): dance/DANCE_W_1 and dance/DANCE_C_2
#           of $KEYPOSE_TEST_DATA, else SOURCE_DIR/../shared/data
# Prints "SKIPPED: <why>" and exits 0 when Node.js, Chromium or playwright-core is missing, or
# the shared dances are absent.
set -euo pipefail
mode=$1
cli=$2
src=$3
which=${4:-flow}
case "$which" in
  flow|controls) ;;
  *) echo "usage: run_study_test.sh demo|shared KEYPOSE_BINARY SOURCE_DIR [flow|controls]" >&2; exit 2 ;;
esac

if ! command -v node >/dev/null 2>&1; then
  echo "SKIPPED: no Node.js (scripts/install-deps installs Debian's nodejs)"; exit 0
fi
why=$(node "$src/tests/browser/study.test.mjs" --why-not)
if [ -n "$why" ]; then echo "SKIPPED: $why"; exit 0; fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() { "$@" >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; echo "FAIL: $*" >&2; exit 1; }; }

case "$mode" in
  demo)
    run "$cli" demo --out "$tmp/example1"
    run "$cli" demo --out "$tmp/example9" --seed 9
    dances=("$tmp/example1" "$tmp/example9")
    ;;
  shared)
    data=${KEYPOSE_TEST_DATA:-$src/../shared/data}
    for d in DANCE_W_1 DANCE_C_2; do
      if [ ! -d "$data/dance/$d" ]; then
        echo "SKIPPED: shared dance $data/dance/$d not found (set KEYPOSE_TEST_DATA or lay out ../shared/data)"
        exit 0
      fi
    done
    run "$cli" analyze "$data/dance/DANCE_W_1" --out "$tmp/DANCE_W_1"
    run "$cli" analyze "$data/dance/DANCE_C_2" --out "$tmp/DANCE_C_2"
    dances=("$tmp/DANCE_W_1" "$tmp/DANCE_C_2")
    ;;
  *) echo "usage: run_study_test.sh demo|shared KEYPOSE_BINARY SOURCE_DIR [flow|controls]" >&2; exit 2 ;;
esac
run "$cli" study create --out "$tmp/study/STUDY.json" --trials 4 "${dances[@]}"

if [ "$which" = controls ]; then
  node --test-reporter=spec "$src/tests/browser/study_controls.test.mjs" \
    --cli "$cli" --study "$tmp/study/STUDY.json" --db "$tmp/votes.sqlite"
  echo "PASS: $mode study, every control of every trial page; the stored votes are the figures chosen"
  exit 0
fi

node --test-reporter=spec "$src/tests/browser/study.test.mjs" \
  --cli "$cli" --study "$tmp/study/STUDY.json" --db "$tmp/votes.sqlite" --choices "$tmp/choices.txt"

# The database: one participant, trials 0 … 3 each answered once, with the choices the page made.
"$cli" study results --db "$tmp/votes.sqlite" --study "$tmp/study/STUDY.json"
"$cli" study results --db "$tmp/votes.sqlite" --study "$tmp/study/STUDY.json" --csv "$tmp/votes.csv" \
  >/dev/null 2>&1
stored=$(/usr/bin/env python3 - "$tmp/votes.csv" <<'EOF'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
assert len({r["participant"] for r in rows}) == 1, "expected one participant"
print(" ".join(r["choice"] for r in sorted(rows, key=lambda r: int(r["trial"]))))
EOF
)
sent=$(cat "$tmp/choices.txt")
if [ "$stored" != "$sent" ]; then
  echo "FAIL: the database holds the choices '$stored'; the page sent '$sent'" >&2; exit 1
fi
echo "PASS: $mode study in the browser, SIGKILL and restart in the middle, resumed; stored choices $stored"

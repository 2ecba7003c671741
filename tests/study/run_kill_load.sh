#!/usr/bin/env bash
# The study server under load while it is killed (docs/study.md, "Reliability"): builds a study
# of two built-in example dances of 16 s each (4 trials per participant; short, so that the
# sanitizer build spends its time on votes, not on megabytes of player data), then runs
# keypose_study_kill_load: 60 concurrent participants on loopback, the server SIGKILLed and
# restarted 5 times, every acknowledged vote checked in the database.
# Usage: run_kill_load.sh KEYPOSE KILL_LOAD [ARGS…] (ARGS are passed on, e.g. --participants 200
# --kills 20).
set -euo pipefail
cli=$1
load=$2
shift 2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

"$cli" demo --out "$tmp/a" --duration-s 16 >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
"$cli" demo --out "$tmp/b" --seed 9 --duration-s 16 >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
"$cli" study create --out "$tmp/study/STUDY.json" --trials 4 "$tmp/a" "$tmp/b" >"$tmp/cli.log" 2>&1 ||
  { cat "$tmp/cli.log"; exit 1; }
"$load" --cli "$cli" --study "$tmp/study/STUDY.json" --db "$tmp/votes.sqlite" \
  --participants 60 --kills 5 --max-seconds 240 "$@"

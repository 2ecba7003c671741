#!/usr/bin/env bash
# compare.html in headless Chromium: `keypose demo` and `keypose compare D D/student`, then the page
# is loaded and run (chromium --dump-dom): no console error or uncaught exception, the summary
# line is compare.json's, the table has one row per REF keypose and one "missed" row per missed
# keypose (docs/compare.md). Lighter than report.test.mjs: no playwright, only Debian's chromium.
# Usage: run_compare_page_test.sh KEYPOSE_BINARY
# Prints "SKIPPED: <why>" and exits 0 without Chromium or python3 (ctest reports a skip).
set -euo pipefail
cli=$1
chromium=${KEYPOSE_CHROMIUM:-/usr/bin/chromium}
[ -x "$chromium" ] || { echo "SKIPPED: no Chromium at $chromium"; exit 0; }
command -v python3 >/dev/null 2>&1 || { echo "SKIPPED: no python3"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$cli" demo --out "$tmp/d" --report none >"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
"$cli" compare "$tmp/d" "$tmp/d/student" --out "$tmp/c" >>"$tmp/cli.log" 2>&1 || { cat "$tmp/cli.log"; exit 1; }
timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --enable-logging=stderr --v=0 \
  --user-data-dir="$tmp/profile" --dump-dom "file://$tmp/c/compare.html" >"$tmp/dom.html" 2>"$tmp/chromium.log"
if grep -E "CONSOLE.*(Uncaught|Error)" "$tmp/chromium.log"; then
  echo "FAIL: the page logged an error"; exit 1
fi
python3 - "$tmp/c/compare.json" "$tmp/dom.html" <<'PY'
import html, json, re, sys
c = json.load(open(sys.argv[1]))
dom = open(sys.argv[2], encoding="utf-8").read()
summary = re.search(r'<p class="summary" id="summary">([^<]*)</p>', dom)
assert summary and html.unescape(summary.group(1)) == c["summary"]["text"], summary
body = dom[dom.index("<tbody>"):dom.index("</tbody>")]
rows = body.count("<tr")
missed = body.count('<tr class="missed"')
assert rows == len(c["keyposes"]), (rows, len(c["keyposes"]))
assert missed == len(c["summary"]["missed"]), (missed, c["summary"]["missed"])
# Worst first: the table opens sorted by rank.
first = re.findall(r"<tr[^>]*><td>(\d+)</td>", body)[:3]
assert first == ["1", "2", "3"], first
print(f"compare.html: {rows} rows, {missed} missed, summary as compare.json")
PY

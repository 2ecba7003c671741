"""The example of docs/python.md prints what the page says it prints, and its Table 1 is the one
`keypose analyze` prints for the same dance."""

import contextlib
import io
import re

import pytest

from conftest import SOURCE_DIR, run_cli, shared_path

PAGE = SOURCE_DIR / "docs" / "python.md"


def example_blocks():
    text = PAGE.read_text(encoding="utf-8")
    section = text[text.index("## Example"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    output = re.search(r"It prints:\n\n```text\n(.*?)```", section, re.S).group(1)
    return code, output


@pytest.mark.shared
def test_example_prints_the_documented_numbers(monkeypatch, tmp_path):
    dance = shared_path("dance/DANCE_C_4")
    code, documented = example_blocks()
    monkeypatch.chdir(SOURCE_DIR)
    monkeypatch.setenv("KEYPOSE_TEST_DATA", str(dance.parent.parent))
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(code, str(PAGE), "exec"), {"__name__": "docs_example"})
    assert printed.getvalue() == documented
    # The table lines are the CLI's PCA lines for the same dance.
    cli = run_cli("analyze", dance, "--out", tmp_path / "cli", "--report", "none").stdout.splitlines()
    table = [line for line in documented.splitlines() if line.startswith("  ")]
    assert len(table) == 4
    start = cli.index(table[0])
    assert cli[start:start + 4] == table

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


def read(relative):
    return (SOURCE_DIR / relative).read_text(encoding="utf-8")


def test_equation_numbers_are_the_papers():
    # Issue 23, item 17: the numbers were one off: E_G is eq. 2, E_L eq. 3, P^d eq. 9, P^l eq. 10,
    # rho eq. 11 (and eq. 12 the error).
    method = read("docs/method.md")
    for row in ("| E_G(t) (eq. 2), E_L(t) (eq. 3) |", "| P^d(t) = W_d (P(t) − K̄) (eq. 9) |",
                "| P^l(t) = K̄ + W_dᵀ P^d(t) (eq. 10) |", "| ρ(d) (eq. 11) |"):
        assert row in method, row
    energy, pca = read("include/keypose/pause/energy.hpp"), read("include/keypose/reduce/pca.hpp")
    assert "E_G(t)  global energy, eq. 2" in energy and "E_L(t)  local energy, eq. 3" in energy
    assert "projection (eq. 9)" in pca and "reconstruction (eq. 10)" in pca
    assert "cumulative contribution ratio (eq. 11)" in pca
    # Nowhere the old numbers (the phrases as they stood on 25bc588).
    stale = ["E_G(t) (eq. 1)", "E_L(t) (eq. 2)", "E_L (eq. 2", "eqs. 1–2", "eqs. 1-2", "eq. 2's v_c",
             "global energy, eq. 1", "local energy, eq. 2", "W_d (P(t) − K̄) (eq. 10)", "P^d(t) (eq. 11)",
             "W_dᵀ P^d(t) (eq. 11)", "W_d (P - K) (eq. 10)", "W_d^T P^d (eq. 11)", "projection (eq. 10)",
             "reconstruction (eq. 11)", "`project(poses, d)` (eq. 10)", "`reconstruct(latent)` (eq. 11)"]
    for path in list((SOURCE_DIR / "docs").glob("*.md")) + list((SOURCE_DIR / "include").rglob("*.hpp")) + \
            list((SOURCE_DIR / "python").rglob("*.py*")) + list((SOURCE_DIR / "python" / "src").glob("*.cpp")):
        text = path.read_text(encoding="utf-8")
        for phrase in stale:
            assert phrase not in text, f"{path}: {phrase}"


def test_the_threshold_is_the_median_of_the_defined_energy():
    # Issue 23, item 17: the median is over frames with a defined energy, not every valid frame.
    method = read("docs/method.md")
    assert "each function's own median over the frames where it is defined" in method
    assert "median over valid frames" not in method

"""keypose.retime returns the arrays `keypose retime` writes, and docs/retime.md's example runs as
the page says (tests/python, through ctest)."""

import json
import re

import numpy as np
import pytest

import keypose
from conftest import SOURCE_DIR, run_cli

PAGE = SOURCE_DIR / "docs" / "retime.md"


def test_python_returns_what_the_cli_writes(demo_input, tmp_path):
    run_cli("retime", demo_input, "--tempo-bpm", 104, "--report", "none", "--out", tmp_path / "cli")
    r = keypose.retime(str(demo_input), tempo_bpm=104)
    written = keypose.read_raw_motion(str(tmp_path / "cli" / "motion"))
    assert r["positions"].shape == written.positions.shape
    # The dance folder stores centre + relative skeleton: the sum comes back to the last bits.
    np.testing.assert_allclose(r["positions"], written.positions, rtol=0, atol=1e-9)
    assert r["rate_hz"] == written.rate_hz == 25.0
    assert r["names"] == written.names
    with open(tmp_path / "cli" / "retime.json", encoding="utf-8") as f:
        doc = json.load(f)
    assert [k["source_s"] for k in doc["knots"]] == r["knots"]["source_s"].tolist()
    assert [k["target_s"] for k in doc["knots"]] == r["knots"]["target_s"].tolist()
    assert doc["tempo_ratio"] == r["tempo_ratio"]
    assert doc["audio_offset_s"] == r["audio_offset_s"]
    assert r["written"] is None
    # Strictly increasing: no input frame shown twice, nothing run backwards.
    assert np.all(np.diff(r["source_frames"]) > 0)


def test_python_writes_with_out(demo_input, tmp_path):
    r = keypose.retime(str(demo_input), tempo_bpm=120, out=str(tmp_path / "py"), report="none")
    assert r["written"]["motion"].endswith("motion")
    assert (tmp_path / "py" / "analysis" / "result.json").is_file()


def test_python_refusals(demo_input):
    with pytest.raises(keypose.OptionError, match="--tempo-bpm"):
        keypose.retime(str(demo_input), tempo_bpm=1000)
    with pytest.raises(keypose.OptionError, match="--to SONG"):
        keypose.retime(str(demo_input))
    with pytest.raises(keypose.OptionError, match="--start-beat"):
        keypose.retime(str(demo_input), tempo_bpm=100, start_beat=-2)
    with pytest.raises(TypeError):
        keypose.retime(str(demo_input), tempo_bpm=100, no_such_option=1)


def example():
    text = PAGE.read_text(encoding="utf-8")
    section = text[text.index("## Example"):]
    commands = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    printed = re.search(r"It prints:\n\n```text\n(.*?)```", section, re.S).group(1)
    return [line.split()[1:] for line in commands.splitlines() if line.startswith("build/keypose ")], printed


def test_the_documented_example_runs_and_prints_what_the_page_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    commands, printed = example()
    assert [c[0] for c in commands] == ["demo", "retime"]
    outputs = [run_cli(*c).stdout for c in commands]
    for line in printed.splitlines():
        assert line in outputs[-1].splitlines(), line
    with open(tmp_path / "retimed" / "analysis" / "result.json", encoding="utf-8") as f:
        result = json.load(f)
    assert result["keypose_evidence"]["locked"]

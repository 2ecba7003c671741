"""keypose.compare returns what `keypose compare` writes (docs/compare.md; tests/python, through
ctest)."""

import json

import pytest

import keypose
from conftest import run_cli


def test_python_returns_what_the_cli_writes(demo, tmp_path):
    run_cli("compare", demo, demo / "student", "--out", tmp_path / "cli")
    with open(tmp_path / "cli" / "compare.json", encoding="utf-8") as f:
        written = json.load(f)
    r = keypose.compare(str(demo), str(demo / "student"), out=str(tmp_path / "py"))
    assert r == written
    with open(tmp_path / "py" / "compare.json", encoding="utf-8") as f:
        assert json.load(f) == written
    assert (tmp_path / "py" / "compare.html").exists()
    # The names the checks read.
    for k in r["keyposes"]:
        assert set(["index", "frame", "hit", "offset_s", "pose_error_m", "parts"]) <= set(k)
    # The 20-s example's student is too short for its beat evidence: the page says why DTW was used.
    assert r["alignment"]["method"] in ("beats", "dtw") and r["alignment"]["reason"]
    assert r["normalisation"]["body_scale"] == pytest.approx(1 / 0.92, abs=0.005)


def test_bad_input_is_an_input_error(demo, tmp_path):
    with pytest.raises(keypose.InputError, match="no such file or folder"):
        keypose.compare(str(tmp_path / "nothing"), str(demo / "student"))
    with pytest.raises(keypose.OptionError, match="--align"):
        keypose.compare(str(demo), str(demo / "student"), align="sideways")

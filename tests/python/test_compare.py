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
    assert r["alignment"]["method"] == "beats"
    with open(demo / "truth.json", encoding="utf-8") as f:
        truth = json.load(f)["student"]
    assert r["summary"]["hits"] == r["summary"]["keyposes"] - len(truth["skipped"])


def test_bad_input_is_an_input_error(demo, tmp_path):
    with pytest.raises(keypose.InputError, match="no such file or folder"):
        keypose.compare(str(tmp_path / "nothing"), str(demo / "student"))
    with pytest.raises(keypose.OptionError, match="--align"):
        keypose.compare(str(demo), str(demo / "student"), align="sideways")

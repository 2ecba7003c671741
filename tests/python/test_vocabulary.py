"""keypose.vocabulary returns what `keypose vocabulary` writes; keypose.analyze(classes=K) what
`keypose analyze --classes K` writes; the clustering agrees with SciPy's average linkage
(tests/python, through ctest; docs/method.md section 8)."""

import json
import shutil

import numpy as np
import pytest

import keypose
from conftest import cli_result, run_cli, shared_path


def test_python_returns_what_the_cli_writes(demo, tmp_path):
    # A second dancer with the very same keyposes: a copy of the analysis.
    copy = tmp_path / "copy"
    copy.mkdir()
    shutil.copyfile(demo / "result.json", copy / "result.json")
    run_cli("vocabulary", demo, copy, "--out", tmp_path / "cli.json")
    with open(tmp_path / "cli.json", encoding="utf-8") as f:
        cli = json.load(f)
    py = keypose.vocabulary(str(demo), str(copy), out=str(tmp_path / "py") + "/")
    with open(tmp_path / "py" / "vocabulary.json", encoding="utf-8") as f:
        written = json.load(f)
    assert py == cli == written
    # The same dance twice: every class holds each keypose of both, and neither misses one.
    assert [d["sequence"] for d in py["dances"]][0] == [d["sequence"] for d in py["dances"]][1]
    assert py["dances"][0]["missed"] == [] and py["dances"][1]["missed"] == []
    assert py["dances"][0]["scale"] == pytest.approx(1.0)


def test_analyze_classes_matches_the_cli(demo_input, tmp_path):
    cli = cli_result(demo_input, tmp_path / "cli", "--classes", 3)["vocabulary"]
    py = keypose.analyze(str(demo_input), classes=3)["vocabulary"]
    assert py == cli
    assert len(py["classes"]) == 3 and py["chosen_by"] == "option"
    assert sorted(m for c in py["classes"] for m in c["members"]) == list(range(len(py["sequence"])))
    for c in py["classes"]:
        assert all(py["sequence"][m] == c["id"] for m in c["members"])


def test_merge_heights_match_scipy_average_linkage(demo_input):
    hierarchy = pytest.importorskip("scipy.cluster.hierarchy")
    distance = pytest.importorskip("scipy.spatial.distance")
    v = keypose.analyze(str(demo_input))["vocabulary"]
    poses = np.array(v["keypose_poses_m"])
    x = poses.reshape(len(poses), -1, 3)
    # The distance of method.md section 8: RMS over markers of the per-marker distance.
    d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(-1).mean(-1))
    z = hierarchy.linkage(distance.squareform(d, checks=False), "average")
    np.testing.assert_allclose(sorted(z[:, 2]), v["merge_heights_m"], rtol=1e-12, atol=1e-12)
    labels = hierarchy.fcluster(z, len(v["classes"]), "maxclust")
    # The same partition (scipy numbers its clusters otherwise).
    pairs = {(a, b) for a, b in zip(labels, v["sequence"])}
    assert len(pairs) == len(v["classes"])
    # Medoid: the member with the least summed distance; spread: RMS to it over the others.
    for c in v["classes"]:
        m = c["members"]
        sums = d[np.ix_(m, m)].sum(1)
        assert m[int(np.argmin(sums))] == c["medoid"]
        if len(m) > 1:
            others = [j for j in m if j != c["medoid"]]
            assert c["spread_m"] == pytest.approx(np.sqrt((d[c["medoid"], others] ** 2).mean()), rel=1e-12)


def test_refusals(demo, tmp_path):
    with pytest.raises(keypose.InputError, match="not a folder"):
        keypose.vocabulary(str(tmp_path / "nothing"))
    with pytest.raises(keypose.InputError, match="no result.json"):
        keypose.vocabulary(str(tmp_path))
    with pytest.raises(keypose.OptionError, match="--classes"):
        keypose.vocabulary(str(demo), classes=100000)
    with pytest.raises(keypose.OptionError, match="--classes: must be 0 or a whole number"):
        keypose.vocabulary(str(demo), classes=-1)
    with pytest.raises(keypose.OptionError):
        keypose.vocabulary()
    with pytest.raises(keypose.InputError, match="given twice"):
        keypose.vocabulary(str(demo), str(demo))


@pytest.mark.shared
def test_real_dances_share_a_vocabulary(tmp_path):
    dirs = []
    for name in ("DANCE_C_2", "DANCE_C_4"):
        run_cli("analyze", shared_path(f"dance/{name}"), "--out", tmp_path / name, "--report", "none")
        dirs.append(str(tmp_path / name))
    v = keypose.vocabulary(*dirs)
    assert v["markers"] and len(v["dances"]) == 2
    k = len(v["vocabulary"]["classes"])
    assert 2 <= k <= 26
    for d in v["dances"]:
        assert sorted(d["hit"] + d["missed"]) == list(range(k))
        # Two takes of one dancer's cha-cha: body sizes within 10 % of each other.
        assert 0.9 < d["scale"] < 1.1

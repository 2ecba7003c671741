"""keypose.beat_align_score / beat_alignment (docs/python.md; docs/method.md "Alignment scores"):
the refusals of bad arrays and options, the references' undefined cases, and agreement with
NumPy/SciPy written from the definitions on seeded random motions (the real dances are checked by
tests/crosscheck/bas_crosscheck.py)."""
import warnings

import numpy as np
import pytest

import keypose

# Both sides in double precision; the scores are means of exp(-d^2/18) over integer d.
TOLERANCE = 1e-9


def motion(frames=300, points=6, seed=7):
    rng = np.random.default_rng(seed)
    # A random walk with pauses: speeds modulated so that there are clear minima.
    steps = rng.normal(size=(frames, points, 3)) * (1.1 + np.sin(np.arange(frames) / 4.0))[:, None, None]
    return np.cumsum(steps, axis=0)


def reference_scores(joints, beats_s, rate):
    signal = pytest.importorskip("scipy.signal")
    ndimage = pytest.importorskip("scipy.ndimage")

    def frames(limit):
        x = np.asarray(beats_s, dtype=float) * rate
        k = np.sign(x) * np.floor(np.abs(x) + 0.5)
        return np.unique(k[(k >= 0) & (k < limit)].astype(np.int64))

    velocity = np.zeros_like(joints)
    velocity[1:] = joints[1:] - joints[:-1]
    envelope = np.sum(np.linalg.norm(velocity, axis=2), axis=1)
    motion_beats = signal.argrelextrema(envelope, np.less, order=10)[0]
    music = frames(len(envelope))
    fact = 0.0 if len(motion_beats) == 0 else float(np.mean(
        [np.exp(-np.min(np.abs(music - m)) ** 2 / 18.0) for m in motion_beats]))
    speed = np.mean(np.sqrt(np.sum((joints[1:] - joints[:-1]) ** 2, axis=2)), axis=1)
    smooth = ndimage.gaussian_filter1d(speed, 5, mode="reflect", truncate=4.0)
    mb = signal.argrelextrema(smooth, np.less)[0]
    music = frames(len(smooth))
    bailando = sum(np.exp(-np.min((mb - b) ** 2) / 18.0) for b in music) / len(music)
    return fact, bailando


def test_native_scores_agree_with_numpy_scipy():
    p = motion()
    beats = np.arange(0.0, 12.0, 0.48) + 0.05
    fact, bailando = reference_scores(p, beats, 25.0)
    assert abs(keypose.beat_align_score(p, 25.0, beats, score_rate="native") - fact) < TOLERANCE
    assert abs(keypose.beat_align_score(p, 25.0, beats, variant="bailando", score_rate="native") - bailando) < TOLERANCE
    assert 0.0 < fact < 1.0 and 0.0 < bailando < 1.0  # not a vacuous case


def test_resampled_scores_agree_with_cubicspline():
    interpolate = pytest.importorskip("scipy.interpolate")
    p = motion(frames=250)
    beats = np.arange(0.0, 10.0, 0.5)
    last = (len(p) - 1) / 25.0
    n = int(np.floor(last * 60)) + 1
    spline = interpolate.CubicSpline(np.arange(len(p)) / 25.0, p.reshape(len(p), -1), axis=0, bc_type="natural")
    q = spline(np.arange(n) / 60.0).reshape(n, p.shape[1], 3)
    fact, bailando = reference_scores(q, beats, 60.0)
    a = keypose.beat_alignment(p, 25.0, beats)
    assert a["frames"] == n and a["score_rate_hz"] == 60.0 and a["resampled"]
    assert abs(a["bas_fact"] - fact) < TOLERANCE
    assert abs(a["bas_bailando"] - bailando) < TOLERANCE
    assert a["bas_fact"] == keypose.beat_align_score(p, 25.0, beats)


@pytest.mark.parametrize("bad, error", [
    (np.full((10, 2, 3), np.nan), ValueError),
    (np.zeros((10, 2, 2)), ValueError),
    (np.zeros((10, 6)), ValueError),
    (np.zeros((0, 2, 3)), ValueError),
    ("positions", TypeError),
])
def test_bad_positions_are_refused(bad, error):
    with pytest.raises(error):
        keypose.beat_align_score(bad, 25.0, [0.5])


@pytest.mark.parametrize("rate", [0, -3, float("nan"), float("inf"), 1e9, "fast", "0"])
def test_bad_score_rates_are_refused(rate):
    with pytest.raises(keypose.OptionError, match="score_rate"):
        keypose.beat_align_score(motion(), 25.0, [0.5], score_rate=rate)


def test_bad_variant_rate_and_beats_are_refused():
    with pytest.raises(keypose.OptionError, match="variant"):
        keypose.beat_align_score(motion(), 25.0, [0.5], variant="aist")
    with pytest.raises(keypose.OptionError):
        keypose.beat_align_score(motion(), 0.0, [0.5])
    with pytest.raises(ValueError, match="beats_s"):
        keypose.beat_align_score(motion(), 25.0, [float("nan")])


def test_undefined_where_the_references_fail():
    p = motion()
    with pytest.warns(UserWarning, match="bas_fact: undefined"):
        assert keypose.beat_align_score(p, 25.0, []) is None
    with pytest.warns(UserWarning, match="divides by zero"):
        assert keypose.beat_align_score(p, 25.0, [100.0], variant="bailando") is None
    # A still motion has no motion beat: FACT is 0 (as the reference), Bailando undefined.
    still = np.zeros((50, 2, 3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert keypose.beat_align_score(still, 25.0, [0.5]) == 0.0
    with pytest.warns(UserWarning, match="no motion beat"):
        assert keypose.beat_align_score(still, 25.0, [0.5], variant="bailando") is None

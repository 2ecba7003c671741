"""Indices, shapes and values that enter the module from Python are checked (issue 23, items 5, 7,
10, 13, 15): a bad one raises a Python exception naming it, never crashes the interpreter."""

import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import keypose

@pytest.fixture(scope="module")
def motion(demo_input):
    return keypose.read_motion(str(demo_input))


@pytest.fixture(scope="module")
def poses(motion):
    return keypose.pose_frames(motion, "world")


def test_evaluate_with_a_keypose_frame_beyond_the_motion_raises(motion, poses):
    # Item 5: this wrote out of bounds (is_keypose[f] = 1) and crashed the interpreter.
    frames = keypose.uniform_frames(motion, 10)
    basis = keypose.Basis.fit(poses, frames)
    with pytest.raises(keypose.InputError, match="keypose_frames: frame 1000000000 is outside the"):
        keypose.evaluate(motion, poses, basis, frames, 3, keypose_frames=[5, 10**9])
    with pytest.raises(keypose.InputError, match="frames: frame"):
        keypose.evaluate(motion, poses, basis, [motion.frames], 3)
    with pytest.raises(keypose.OptionError, match="a frame index is negative"):
        keypose.evaluate(motion, poses, basis, frames, 3, keypose_frames=[-1])
    result = keypose.evaluate(motion, poses, basis, frames, 3, keypose_frames=[0, motion.frames - 1])
    assert result.dim == 3


def test_a_basis_takes_each_frame_once(poses):
    # Item 15: fit([0, 0, 0]) was accepted and claimed rho = 1.
    with pytest.raises(keypose.InputError, match="frame 0 is given twice"):
        keypose.Basis.fit(poses, [0, 0, 0])
    with pytest.raises(keypose.InputError, match="at least 2 frames"):
        keypose.Basis.fit(poses, [4])


def test_evaluate_beyond_the_rank_is_capped_with_a_warning(motion, poses):
    # Item 7: d >= M gave components the eigen-solver chose.
    basis = keypose.Basis.fit(poses, [10, 40, 70])
    assert basis.rank == 2
    with pytest.warns(UserWarning, match="beyond the basis's rank 2"):
        capped = keypose.evaluate(motion, poses, basis, [10, 40, 70], 3)
    assert capped.dim == 2 and capped.rank == 2
    assert capped.latent.shape == (motion.frames, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exact = keypose.evaluate(motion, poses, basis, [10, 40, 70], 2)
    assert exact.error_total_m == capped.error_total_m


def test_reduce_with_few_keyposes_reports_the_dimension_used(motion):
    reduction = keypose.reduce(motion, [10, 40, 70], dim=3)
    assert reduction.dim == 3
    assert reduction.keypose.dim == 2 and reduction.uniform.dim == 2
    assert any("both are evaluated at d = 2" in w for w in reduction.warnings)


def test_signals_channels_first_or_not_finite_are_refused():
    rate = 8000.0
    t = np.arange(int(8 * rate)) / rate
    clicks = (np.sin(2 * np.pi * 2 * t) > 0.999).astype(np.float32)
    stereo = np.stack([clicks, clicks])  # (2, N): channels first
    with pytest.raises(ValueError, match=f"shape 2 x {clicks.size} \\(more channels than samples: channels first\\? pass signal.T\\)"):
        keypose.track_beats(stereo, rate_hz=rate)
    assert keypose.track_beats(stereo.T, rate_hz=rate).tempo_bpm > 0  # samples x channels reads
    for bad, word in ((np.nan, "NaN"), (np.inf, "infinite")):
        signal = clicks.copy()
        signal[100] = bad
        with pytest.raises(keypose.InputError, match=f"sample 100 of {clicks.size} is {word}"):
            keypose.track_beats(signal, rate_hz=rate)
    with pytest.raises(keypose.InputError, match="sample 0 .* is NaN"):
        keypose.track_beats(np.full(clicks.size, np.nan, np.float32), rate_hz=rate)  # was "silent"


def test_options_state_their_range_in_words(demo_input):
    # Item 13: dim=-1 said "expected >= 0" although 0 is refused too.
    with pytest.raises(keypose.OptionError, match="--dim: must be a whole number from 1 to 3 × the markers, got -1"):
        keypose.analyze(str(demo_input), dim=-1)
    with pytest.raises(keypose.OptionError, match="--frozen-min-frames: must be 0 \\(off\\) or a whole number ≥ 2, got -5"):
        keypose.read_motion(str(demo_input), frozen_min_frames=-5)
    # Item 10: a threshold speed of 0 (or below) was taken for "unset".
    assert keypose.analyze_defaults()["threshold_m_s"] is None
    for bad in (0, 0.0, -1.0, float("nan")):
        with pytest.raises(keypose.OptionError, match="--threshold-m-s: must be a speed in \\(0, 1000\\] m/s"):
            keypose.find_pauses(keypose.read_motion(str(demo_input)), threshold_m_s=bad)


# A property test over the index arguments: seeded random calls with edge values (negative,
# zero, the last index, one past it, 2^31, 2^32, 2^53, 2^63, 2^64, huge, NaN, bool). Each call
# returns or raises a Python exception. The calls run in a child interpreter that prints each
# case before making it, so that a crash names the case that caused it.
FUZZ = textwrap.dedent("""
    import random, sys
    import numpy as np
    import keypose
    # What a refused argument may raise: the module's own errors (both ValueError), or what
    # pybind11 raises for a value of the wrong type or beyond a C++ integer.
    REFUSALS = (keypose.InputError, keypose.OptionError, ValueError, TypeError, OverflowError)
    motion = keypose.read_motion(sys.argv[1])
    n = motion.frames
    poses = keypose.pose_frames(motion, "heading")
    basis = keypose.Basis.fit(poses, keypose.uniform_frames(motion, 12))
    dims = basis.dims
    rng = random.Random(23)
    edges = [-2**64, -2**63, -1, 0, 1, 2, n - 1, n, n + 1, dims - 1, dims, dims + 1, 2**31, 2**32, 2**53,
             2**63 - 1, 2**63, 2**64 - 1, 2**64, 10**30]
    def index():
        r = rng.random()
        if r < 0.6:
            return rng.choice(edges)
        if r < 0.9:
            return rng.randrange(-3, n + 3)
        return rng.choice([1.5, float("nan"), float("inf"), True, None, "3"])
    def frames():
        k = rng.choice([0, 1, 2, 3, 5])
        if rng.random() < 0.5:
            return rng.sample(range(n), k)  # valid: the call must get through
        return [index() for _ in range(k)]
    calls = {
        "Basis.fit": lambda: keypose.Basis.fit(poses, frames()),
        "evaluate": lambda: keypose.evaluate(motion, poses, basis, frames(), index(), keypose_frames=frames()),
        "Basis.contribution": lambda: basis.contribution(index()),
        "Basis.project": lambda: basis.project(poses.data[:3], index()),
        "Basis.reconstruct": lambda: basis.reconstruct(np.zeros((2, rng.choice([0, 1, 3, dims - 1, dims, dims + 1])))),
        "uniform_frames": lambda: keypose.uniform_frames(motion, index()),
        "marker_velocities": lambda: keypose.marker_velocities(motion, index()),
        "reduce": lambda: keypose.reduce(motion, frames(), dim=index()),
        "select_keyposes": lambda: keypose.select_keyposes(
            motion, [rng.choice([float("nan"), float("inf"), -1.0, 1e300, rng.uniform(0, n / motion.rate_hz)]) for _ in range(6)],
            [keypose.Candidate(rng.randrange(0, 2**64), rng.choice([float("nan"), rng.uniform(0, n / motion.rate_hz)])) for _ in range(4)],
            window_s=rng.choice([0.1, 1.0])),
        "Candidate": lambda: keypose.Candidate(index(), 1.0),
        "to_world": lambda: poses.to_world(np.zeros((rng.choice([0, 1, n - 1, n, n + 1]), rng.choice([dims - 3, dims])))),
    }
    for round_ in range(200):
        for name, call in calls.items():
            print(round_, name, flush=True)
            try:
                call()
            except REFUSALS:
                pass
    print("done", flush=True)
""")


def last_line(out):
    if isinstance(out, bytes):
        out = out.decode(errors="replace")
    lines = (out or "").strip().splitlines()
    return lines[-1] if lines else "(before the first call)"


def test_index_arguments_never_crash(demo_input):
    # On 25bc588 the child crashed at "evaluate" (keypose_frames beyond the motion) and hung at
    # "marker_velocities" (half_window_frames = 2^63: a loop of 2^63 taps).
    try:
        proc = subprocess.run([sys.executable, "-c", FUZZ, str(demo_input)], capture_output=True, text=True,
                              env=dict(os.environ), timeout=300)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"the child hung (5 min) at: {last_line(e.stdout)}")
    assert proc.returncode == 0, f"the child died (code {proc.returncode}) at: {last_line(proc.stdout)}\n{proc.stderr[-2000:]}"
    assert last_line(proc.stdout) == "done"

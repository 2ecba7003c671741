"""Arrays have the documented shapes, dtypes and units; views share the C++ memory (no copy) and
keep their owner alive; the stage functions compute what the whole analysis computes."""

import gc
import math
import wave

import numpy as np
import pytest

import keypose
from conftest import shared_path

# Two computations of the same float64 numbers by different summation orders (NumPy against the
# library's loops) agree to this relative tolerance: ~1e3 ulps, far below any unit in the results.
REL_TOL_REORDERED = 1e-12


def data_address(array):
    return array.__array_interface__["data"][0]


def test_motion_arrays_shapes_dtypes_units(demo_input):
    motion = keypose.read_motion(str(demo_input))
    frames, markers = motion.frames, motion.markers
    assert (frames, markers) == (500, 23)  # 20 s at 25 Hz, the dance-folder layout
    assert motion.rate_hz == 25.0
    assert motion.positions.shape == (frames, markers, 3) and motion.positions.dtype == np.float64
    assert motion.status.shape == (frames,) and motion.status.dtype == np.uint8
    assert motion.valid.shape == (frames,) and motion.valid.dtype == np.bool_
    assert np.array_equal(motion.valid, motion.status == 0)
    assert motion.valid.sum() == motion.valid_frames
    assert len(motion.names) == markers
    assert np.allclose(motion.times_s, np.arange(frames) / 25.0, rtol=0, atol=0)
    # Metres, y up: the dance folder stores centimetres; a standing figure is 1-2 m tall.
    assert motion.source_unit == "cm"
    height = motion.positions[:, :, 1].max(axis=1) - motion.positions[:, :, 1].min(axis=1)
    assert 1.0 < np.median(height) < 2.2
    # The body centre is the mean of the centre markers.
    centre = motion.positions[:, motion.centre_markers, :].mean(axis=1)
    assert np.allclose(motion.centres_m, centre, rtol=0, atol=1e-12)


def test_positions_are_a_read_only_view_that_keeps_the_motion_alive(demo_input):
    motion = keypose.read_motion(str(demo_input))
    a, b = motion.positions, motion.positions
    assert data_address(a) == data_address(b)  # the same memory each time: no copy
    assert not a.flags.writeable and a.flags.c_contiguous
    with pytest.raises(ValueError):
        a[0, 0, 0] = 1.0
    first = float(a[0, 0, 0])
    del motion, b
    gc.collect()
    assert a[0, 0, 0] == first  # the view still owns a reference to its motion


def test_raw_motion_units_against_prepared(demo_input):
    raw = keypose.read_raw_motion(str(demo_input))
    assert raw.unit == "cm" and raw.positions.dtype == np.float64
    motion = keypose.prepare(raw, frozen_min_frames=0)
    # Same axes (y up), centimetres → metres: exactly a factor 100 (the reader's world = skeleton + centre).
    assert np.allclose(motion.positions, raw.positions / 100.0, rtol=1e-15, atol=1e-15)


def test_raw_motion_from_millimetres():
    rng = np.random.default_rng(7)
    mm = rng.normal(0.0, 300.0, size=(50, 4, 3))
    mm[:, :, 1] += 1000.0
    motion = keypose.prepare(keypose.RawMotion(mm, rate_hz=100.0, unit="mm", up_axis="y"), frozen_min_frames=0)
    assert motion.rate_hz == 100.0 and motion.source_unit == "mm"
    assert motion.positions.shape == (50, 4, 3)
    np.testing.assert_allclose(motion.positions, mm / 1000.0, rtol=1e-15)


@pytest.mark.shared
def test_c3d_in_millimetres_reads_in_metres():
    # c3dorg Eb015pi: POINT:UNITS mm. Distances between markers do not depend on the axes chosen,
    # so prepared (m) distances are raw (mm) ones / 1000 wherever neither sample was missing.
    path = shared_path("motion/c3d/c3dorg_s01_Eb015pi.c3d")
    raw = keypose.read_raw_motion(str(path))
    motion = keypose.read_motion(str(path), gap_fill="none")
    assert raw.unit == "mm" and motion.source_unit == "mm"
    assert motion.names == raw.names  # no point dropped in this take
    d_raw = np.linalg.norm(raw.positions[:, 0] - raw.positions[:, 1], axis=1)
    d_m = np.linalg.norm(motion.positions[:, 0] - motion.positions[:, 1], axis=1)
    seen = np.isfinite(d_raw)
    assert seen.sum() > 100
    np.testing.assert_allclose(d_m[seen], d_raw[seen] / 1000.0, rtol=1e-12)


def test_analysis_arrays(demo_analysis):
    a = demo_analysis
    r = a.result
    frames, markers, d = r["frames"], r["input"]["motion"]["markers"], r["dim"]
    assert a.pauses.energy_global_m_s.shape == (frames,) and a.pauses.energy_local_m_s.dtype == np.float64
    assert a.beats_s.shape == (len(r["beats_s"]),) and np.all(np.diff(a.beats_s) > 0)
    assert np.array_equal(a.beats_s, r["beats_s"])
    assert np.array_equal(a.keyposes.frames, [k["frame"] for k in r["keyposes"]])
    assert a.keyposes.frames.dtype == np.uint64
    assert np.array_equal(a.pauses.candidate_frames, [c["frame"] for c in r["candidates"]])
    for name, basis in (("keypose", a.keypose_basis), ("uniform", a.uniform_basis), ("all_frames", a.all_frames_basis)):
        expected = r["pca"][name]
        assert basis.name == name
        assert basis.latent.shape == (frames, d) and basis.latent.dtype == np.float64
        assert list(basis.contribution) == expected["contribution"]
        assert basis.error_total_m == expected["error_total_m"]
        assert list(basis.eigenvalues_m2) == expected["eigenvalues_m2"]
        assert list(basis.frames) == expected["frames_used"]
    assert a.keypose_basis.reconstruction_m.shape == (frames, markers, 3)
    assert a.all_frames_basis.reconstruction_m is None  # never kept (docs/python.md)
    # The energies as energy.csv has them: NaN where undefined, metres per second (a dancer's
    # markers move at well under 10 m/s).
    e = a.pauses.energy_global_m_s
    assert np.isnan(e[0]) and 0.0 < np.nanmedian(e) < 10.0


def test_stage_functions_reproduce_the_analysis(demo_input, demo_analysis):
    a = demo_analysis
    motion = keypose.read_motion(str(demo_input))
    pauses = keypose.find_pauses(motion)
    np.testing.assert_array_equal(pauses.energy_global_m_s, a.pauses.energy_global_m_s)
    assert [c.frame for c in pauses.candidates] == list(a.pauses.candidate_frames)
    beats = keypose.track_beats(str(demo_input / "audio.wav"))
    np.testing.assert_array_equal(beats.beats_s, a.beats.beats_s)
    offset = a.audio["offset_s"]
    in_motion = beats.beats_s - offset
    in_motion = in_motion[(in_motion >= 0) & (in_motion <= motion.duration_s)]
    keyposes = keypose.select_keyposes(motion, in_motion, pauses)
    np.testing.assert_array_equal(keyposes.frames, a.keyposes.frames)
    reduction = keypose.reduce(motion, keyposes.frames)
    assert list(reduction.keypose.contribution) == list(a.keypose_basis.contribution)
    assert reduction.uniform.error_total_m == a.uniform_basis.error_total_m


def test_basis_fit_project_reconstruct_and_errors(demo_input, demo_analysis):
    a = demo_analysis
    motion = keypose.read_motion(str(demo_input))
    poses = keypose.pose_frames(motion, "heading")
    assert poses.data.shape == (motion.frames, 3 * motion.markers)
    basis = keypose.Basis.fit(poses, a.keyposes.frames)
    d = a.result["dim"]
    assert basis.components.shape == (basis.dims, basis.dims)
    np.testing.assert_allclose(basis.components @ basis.components.T, np.eye(basis.dims), atol=1e-10)
    assert [basis.contribution(i) for i in range(1, 6)] == list(a.keypose_basis.contribution)
    # Eq. 10 by NumPy against the library.
    latent = basis.project(poses, d)
    np.testing.assert_allclose(latent, (poses.data - basis.mean) @ basis.components[:d].T, rtol=0, atol=1e-9)
    # The analysis projects all frames at once (another summation order): equal to rounding.
    np.testing.assert_allclose(latent, a.keypose_basis.latent, rtol=0, atol=1e-12)
    assert basis.project(poses.data[3], d).shape == (d,)
    # Eq. 11 and the world mapping give the analysis' reconstruction; eq. 12 its error.
    back = basis.reconstruct(latent)
    np.testing.assert_allclose(back, basis.mean + latent @ basis.components[:d], rtol=0, atol=1e-9)
    world = poses.to_world(back)
    np.testing.assert_allclose(world, a.keypose_basis.reconstruction_m, rtol=0, atol=1e-12)
    valid = motion.valid
    per_frame = np.linalg.norm((world - motion.positions).reshape(motion.frames, -1), axis=1)
    error = per_frame[valid].sum()
    assert math.isclose(error, a.keypose_basis.error_total_m, rel_tol=REL_TOL_REORDERED)
    # evaluate() with the same basis is the analysis' keypose basis.
    again = keypose.evaluate(motion, poses, basis, a.keyposes.frames, d, a.keyposes.frames, name="keypose")
    assert again.error_total_m == a.keypose_basis.error_total_m
    np.testing.assert_array_equal(keypose.uniform_frames(motion, len(a.keyposes.frames)), a.uniform_basis.frames)


def test_marker_velocities(demo_input):
    motion = keypose.read_motion(str(demo_input))
    v = keypose.marker_velocities(motion, 1)
    assert v.shape == (motion.frames, motion.markers, 3) and v.flags.writeable
    # h = 1: the central difference, m/s.
    expected = (motion.positions[2:] - motion.positions[:-2]) * motion.rate_hz / 2.0
    ok = motion.valid[2:] & motion.valid[:-2] & motion.valid[1:-1]
    np.testing.assert_allclose(v[1:-1][ok], expected[ok], rtol=1e-12, atol=1e-12)


def test_track_beats_of_a_signal(demo_input):
    with wave.open(str(demo_input / "audio.wav")) as w:
        rate, channels = w.getframerate(), w.getnchannels()
        pcm = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").reshape(-1, channels)
    signal = pcm.astype(np.float32) / 32768.0
    from_file = keypose.track_beats(str(demo_input / "audio.wav"))
    from_signal = keypose.track_beats(signal if channels > 1 else signal[:, 0], rate_hz=rate)
    assert from_signal.onset.dtype == np.float32
    assert from_signal.tempo_curve.shape == (len(from_signal.tempo_curve), 2)
    assert from_signal.duration_s == pytest.approx(pcm.shape[0] / rate)
    # The same song decoded by libsndfile and by Python's wave: the same beats to a tenth of a millisecond.
    assert len(from_signal.beats_s) == len(from_file.beats_s)
    np.testing.assert_allclose(from_signal.beats_s, from_file.beats_s, rtol=0, atol=1e-4)
    # A time shift of the signal moves every beat by the same amount.
    shift_s = 0.5
    shifted = np.concatenate([np.zeros((int(shift_s * rate), channels), np.float32), signal]).mean(axis=1)
    later = keypose.track_beats(shifted, rate_hz=rate)
    common = min(len(later.beats_s), len(from_signal.beats_s)) - 2
    np.testing.assert_allclose(later.beats_s[-common:], from_signal.beats_s[-common:] + shift_s, atol=0.02)

"""Writing motion files: write → read round trips."""

import numpy as np
import pytest

import keypose

# TRC and CSV store decimal text: the writer's digits keep a micrometre (1e-6 m) or better.
TEXT_ROUND_TRIP_M = 1e-6


@pytest.mark.parametrize("ext", ["trc", "csv", "c3d"])
def test_motion_round_trip(demo_input, tmp_path, ext):
    motion = keypose.read_motion(str(demo_input))
    path = tmp_path / f"take.{ext}"
    warnings = keypose.write_motion(path, motion)
    assert isinstance(warnings, list)
    back = keypose.read_raw_motion(str(path))
    assert back.names == motion.names
    assert back.rate_hz == pytest.approx(motion.rate_hz)
    assert back.positions.shape == motion.positions.shape
    scale = {"m": 1.0, "cm": 0.01, "mm": 0.001}[back.unit]
    # C3D stores float32: a relative 6e-8 of a few metres.
    tol = 1e-6 if ext == "c3d" else TEXT_ROUND_TRIP_M
    np.testing.assert_allclose(back.positions * scale, motion.positions, rtol=0, atol=tol)


def test_raw_motion_is_written_as_stored(tmp_path):
    mm = np.arange(5 * 3 * 3, dtype=np.float64).reshape(5, 3, 3) * 10.0
    mm[2, 1, :] = np.nan  # a gap stays a gap
    raw = keypose.RawMotion(mm, rate_hz=60.0, names=["A", "B", "C"], unit="mm")
    keypose.write_motion(tmp_path / "take.trc", raw)
    back = keypose.read_raw_motion(tmp_path / "take.trc")
    assert back.unit == "mm" and back.names == ["A", "B", "C"] and back.rate_hz == 60.0
    np.testing.assert_allclose(back.positions, mm, rtol=0, atol=1e-9)
    assert np.isnan(back.positions[2, 1]).all()


def test_write_errors_name_the_file(demo_input, tmp_path):
    motion = keypose.read_motion(str(demo_input))
    with pytest.raises(keypose.InputError, match="take.xyz"):
        keypose.write_motion(tmp_path / "take.xyz", motion)

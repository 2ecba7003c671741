"""Errors raise the right exception, with the file (or the option) in the message."""

import numpy as np
import pytest

import keypose


def test_exception_classes():
    assert issubclass(keypose.InputError, ValueError)
    assert issubclass(keypose.OptionError, ValueError)
    assert not issubclass(keypose.InputError, keypose.OptionError)
    assert "file" in keypose.InputError.__doc__ and "option" in keypose.OptionError.__doc__


def test_missing_file_names_it(tmp_path):
    path = tmp_path / "no_such_take.c3d"
    for call in (lambda: keypose.read_motion(str(path)), lambda: keypose.analyze(str(path)),
                 lambda: keypose.read_raw_motion(path)):
        with pytest.raises(keypose.InputError, match="no_such_take.c3d"):
            call()
    with pytest.raises(keypose.InputError, match="no_such_song.wav"):
        keypose.track_beats(str(tmp_path / "no_such_song.wav"))


@pytest.mark.parametrize("name, content", [
    ("broken.c3d", b"\x02\x50" + b"\x00" * 40),
    ("broken.trc", b"PathFileType\t4\t(X/Y/Z)\tbroken.trc\nnot a header\n"),
    ("broken.bvh", b"HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n"),
    ("broken.csv", b"time_s,a_x_m\n0,1\nzzz,2\n"),
])
def test_malformed_file_names_it(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(keypose.InputError) as info:
        keypose.read_motion(str(path))
    assert str(path) in str(info.value)


def test_malformed_dance_folder_names_the_file(tmp_path):
    (tmp_path / "config.json").write_text('{"start_position": 0, "end_position": 2}')
    (tmp_path / "skeletons.json").write_text('{"length": 2, "center": [[0,0,0]], "skeletons": []}')
    with pytest.raises(keypose.InputError, match="skeletons.json"):
        keypose.analyze(str(tmp_path))


def test_malformed_song_names_it(demo_input, tmp_path):
    song = tmp_path / "song.wav"
    song.write_bytes(b"RIFF\x00\x00\x00\x00WAVEjunk")
    with pytest.raises(keypose.InputError, match="song.wav"):
        keypose.analyze(str(demo_input), audio=str(song))


def test_bad_options(demo_input):
    with pytest.raises(keypose.OptionError, match="--pose"):
        keypose.analyze(str(demo_input), pose="sideways")
    with pytest.raises(keypose.OptionError, match="--energy"):
        keypose.analyze(str(demo_input), energy="momentum")
    with pytest.raises(keypose.OptionError, match="--weights-preset"):
        keypose.analyze(str(demo_input), weights_preset="feet")
    with pytest.raises(keypose.OptionError, match="--up-axis"):
        keypose.read_motion(str(demo_input), up_axis="w")
    with pytest.raises(keypose.OptionError, match="weights"):
        keypose.analyze(str(demo_input), weights=[1.0, 2.0])  # 2 weights for 23 markers
    with pytest.raises(keypose.OptionError, match="--dim"):
        keypose.analyze(str(demo_input), dim=-1)
    motion = keypose.read_motion(str(demo_input))
    with pytest.raises(keypose.OptionError, match="read_motion"):
        keypose.analyze(motion, gap_fill="none")  # a preparation option for a prepared motion
    with pytest.raises(keypose.OptionError, match="--min-bpm: must be in"):  # the CLI's name (issue 23)
        keypose.track_beats(np.zeros(8000, np.float32), rate_hz=8000.0, min_bpm=0.0)


def test_unknown_or_mistyped_keywords_raise_type_error(demo_input):
    with pytest.raises(TypeError, match="analyze\\(\\) got an unexpected keyword argument 'windows_s'"):
        keypose.analyze(str(demo_input), windows_s=0.1)
    with pytest.raises(TypeError, match="'dim'"):
        keypose.read_motion(str(demo_input), dim=3)  # an option of another stage
    with pytest.raises(TypeError, match="prepare\\(\\) got an unexpected keyword argument 'rate_hz'"):
        keypose.prepare(keypose.read_raw_motion(str(demo_input)), rate_hz=25.0)  # a reading option
    with pytest.raises(TypeError, match="window-s: expected a number, got str"):
        keypose.analyze(str(demo_input), window_s="0.1")
    with pytest.raises(TypeError, match="dim: expected an int"):
        keypose.analyze(str(demo_input), dim=3.0)
    with pytest.raises(TypeError, match="constant-tempo: expected a bool"):
        keypose.analyze(str(demo_input), constant_tempo=1)
    with pytest.raises(TypeError, match="keypose.Motion"):
        keypose.find_pauses(np.zeros((3, 2, 3)))
    with pytest.raises(TypeError, match="rate_hz"):
        keypose.track_beats(np.zeros(100, np.float32))


def test_shape_errors(demo_input):
    motion = keypose.read_motion(str(demo_input))
    poses = keypose.pose_frames(motion)
    basis = keypose.Basis.fit(poses, [0, 10, 20, 30])
    with pytest.raises(ValueError, match="69 values per row"):
        basis.project(np.zeros((4, 5)), 2)
    with pytest.raises(keypose.OptionError, match="d: must be in"):
        basis.project(poses, 0)
    with pytest.raises(keypose.InputError):
        keypose.Basis.fit(poses, [3])  # one frame has no covariance
    with pytest.raises(keypose.OptionError, match="outside"):
        keypose.Basis.fit(poses, [0, 10**6])
    with pytest.raises(ValueError, match="axis 2"):
        keypose.RawMotion(np.zeros((4, 2, 2)), rate_hz=10.0)


ANIMATION = __import__("pathlib").Path(__file__).resolve().parents[1] / "data" / "animation"


def test_take_of_an_animation_file(tmp_path):
    fbx = str(ANIMATION / "cmu_01_01.fbx")
    raw = keypose.read_raw_motion(fbx, take="cmu_01_01")
    assert raw.frames == 120 and raw.rate_hz == 120.0
    assert keypose.read_motion(fbx, take="cmu_01_01").frames == 120
    with pytest.raises(keypose.InputError, match='no animation named "walk"; the file\'s are "cmu_01_01"'):
        keypose.read_raw_motion(fbx, take="walk")
    with pytest.raises(keypose.OptionError, match="take"):
        (tmp_path / "a.bvh").write_text("HIERARCHY\n")
        keypose.read_motion(str(tmp_path / "a.bvh"), take="x")

"""The same dance gives identical numbers through Python and the CLI: keypose.analyze() returns
exactly the result.json that `keypose analyze` writes (key for key, value for value, compared as
parsed JSON: every float to the last bit), with the same options under the same names and
defaults, and the same messages for bad options."""

import json
import re

import pytest

import keypose
from conftest import cli_result, run_cli, shared_path

# Options of `keypose analyze` that are not analysis options: the outputs (Analysis.write's
# arguments) and the song, which is analyze()'s second positional argument.
OUTPUT_OPTIONS = {"out", "report", "report_audio", "figures", "audio", "help"}


def cli_analyze_options():
    """{python_name: default} of `keypose analyze --help`: None where the help shows no default."""
    text = run_cli("analyze", "--help").stdout
    options = {}
    for m in re.finditer(r"^\s+(?:-\w,)?--([a-z][a-z0-9-]*)(?: (\S+))?", text, re.M):
        name, spec = m.group(1).replace("-", "_"), m.group(2)
        if spec is None:
            options[name] = False  # a flag
        elif "=" in spec:
            options[name] = spec.rsplit("=", 1)[1]
        else:
            options[name] = None
    return options


def test_keyword_options_are_the_cli_long_options_with_its_defaults():
    cli = cli_analyze_options()
    python = keypose.analyze_defaults()
    assert set(cli) - OUTPUT_OPTIONS == set(python), "a CLI option without a keyword, or the reverse"
    for name, shown in cli.items():
        if name in OUTPUT_OPTIONS or shown is None:
            continue
        default = python[name]
        if isinstance(default, bool):
            assert default is shown, name
        elif isinstance(default, (int, float)):
            assert default == float(shown), name
        else:
            assert default == shown, name


def test_demo_result_equals_result_json(demo_input, tmp_path):
    expected = cli_result(demo_input, tmp_path / "cli")
    got = keypose.analyze(str(demo_input))
    assert list(got) == list(expected)  # the same keys in the same order
    assert got == expected
    # A pathlib.Path gives the same (the source recorded is the same string).
    assert keypose.analyze(demo_input) == expected


def test_demo_result_with_options_equals_the_cli(demo_input, tmp_path):
    cli_options = ["--pose", "world", "--dim", "4", "--window-s", "0.08", "--energy", "vector",
                   "--constant-tempo", "--threshold-quantile", "0.4", "--gap-fill", "linear",
                   "--weights-preset", "extremities", "--audio-offset-s", "2.0", "--min-bpm", "60"]
    expected = cli_result(demo_input, tmp_path / "cli", *cli_options)
    got = keypose.analyze(str(demo_input), pose="world", dim=4, window_s=0.08, energy="vector",
                          constant_tempo=True, threshold_quantile=0.4, gap_fill="linear",
                          weights_preset="extremities", audio_offset_s=2.0, min_bpm=60)
    assert got == expected
    assert got["options"]["pose"] == "world" and got["dim"] == 4  # the options did reach the run


def test_demo_result_from_a_motion_and_an_explicit_song(demo_input, tmp_path):
    expected = cli_result(demo_input, tmp_path / "cli", "--audio", demo_input / "audio.wav",
                          "--gap-fill", "none")
    motion = keypose.read_motion(str(demo_input), gap_fill="none")
    assert keypose.analyze(motion, audio=str(demo_input / "audio.wav")) == expected
    # The Analysis holds the same dict, and writes the same result.json as the CLI.
    analysis = keypose.analysis(motion, audio=str(demo_input / "audio.wav"))
    assert analysis.result == expected
    written = analysis.write(tmp_path / "py", report="none")
    assert str(tmp_path / "py" / "result.json") in written
    with open(tmp_path / "py" / "result.json", encoding="utf-8") as f:
        assert json.load(f) == expected
    for name in ("energy.csv", "keyposes.csv", "latent_keypose.csv", "beats.txt"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_weights_file_and_explicit_weights(demo_input, tmp_path):
    motion = keypose.read_motion(str(demo_input))
    weights = tmp_path / "weights.txt"
    weights.write_text(f"{motion.names[0]},3\n{motion.names[5]},0.5\n")
    expected = cli_result(demo_input, tmp_path / "cli", "--weights", weights, "--default-weight", "2")
    assert keypose.analyze(str(demo_input), weights=str(weights), default_weight=2) == expected
    # The same weights as a sequence, one per marker.
    per_marker = [2.0] * motion.markers
    per_marker[0], per_marker[5] = 3.0, 0.5
    assert keypose.analyze(motion, weights=per_marker) == expected


def test_beats_equal_the_cli_json(demo_input):
    song = demo_input / "audio.wav"
    expected = json.loads(run_cli("beats", song, "--format", "json").stdout)
    assert keypose.track_beats(str(song)).to_dict() == expected
    expected = json.loads(run_cli("beats", song, "--format", "json", "--constant-tempo", "--max-bpm", "180").stdout)
    assert keypose.track_beats(song, constant_tempo=True, max_bpm=180).to_dict() == expected


def test_describe_equals_keypose_info(demo_input):
    expected = json.loads(run_cli("info", demo_input).stdout)
    assert keypose.read_raw_motion(str(demo_input)).describe() == expected


@pytest.mark.parametrize("kwargs, cli_args", [
    ({"window_s": 5.0}, ["--window-s", "5"]),
    ({"dim": 0}, ["--dim", "0"]),
    ({"min_bpm": 300.0}, ["--min-bpm", "300"]),
    ({"max_gap_s": -1.0}, ["--max-gap-s", "-1"]),
    ({"threshold_quantile": 1.5}, ["--threshold-quantile", "1.5"]),
    ({"frozen_min_frames": 1}, ["--frozen-min-frames", "1"]),
    ({"heading": "a,b,c"}, ["--heading", "a,b,c"]),
    ({"centre": "no_such_point"}, ["--centre", "no_such_point"]),
])
def test_bad_options_raise_option_error_with_the_cli_message(demo_input, tmp_path, kwargs, cli_args):
    proc = run_cli("analyze", demo_input, "--out", tmp_path / "out", "--report", "none", *cli_args, check=False)
    assert proc.returncode == 1
    prefix = "keypose: bad option: "
    assert proc.stderr.startswith(prefix)
    with pytest.raises(keypose.OptionError) as info:
        keypose.analyze(str(demo_input), **kwargs)
    assert str(info.value) == proc.stderr[len(prefix):].rstrip("\n")


@pytest.mark.shared
def test_shared_dance_result_equals_result_json(tmp_path):
    dance = shared_path("dance/DANCE_C_4")
    expected = cli_result(dance, tmp_path / "cli")
    got = keypose.analyze(str(dance))
    assert got == expected
    # Frozen frames of this take are found and left out, as the CLI says.
    assert got["input"]["motion"]["frozen_frames"] > 0
    expected = cli_result(dance, tmp_path / "cli4", "--dim", "4", "--pose", "relative")
    assert keypose.analyze(str(dance), dim=4, pose="relative") == expected


@pytest.mark.shared
def test_shared_c3d_result_equals_result_json(tmp_path):
    # A C3D in millimetres, z up, with a song given: the reading and preparation path of another format.
    take = shared_path("motion/c3d/choreonet_mm_tg_02_1.c3d")
    song = shared_path("beats") / sorted(p.name for p in shared_path("beats").glob("*.wav"))[0]
    expected = cli_result(take, tmp_path / "cli", "--audio", song)
    assert keypose.analyze(str(take), audio=str(song)) == expected

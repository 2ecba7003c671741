# Type stubs of the Python module keypose (the compiled keypose._keypose, re-exported): editors
# complete and type checkers check from this file. Units: metres (m), seconds (s), Hz, BPM.
# tests/python/test_stubs.py checks it against the module: every name, method and default.
import os
from typing import Literal, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
FloatArray = npt.NDArray[np.float64]
Names = Union[str, Sequence[str]]
PoseSpace = Literal["world", "relative", "heading"]

class InputError(ValueError):
    """Bad input data: the message names the file and where in it."""

class OptionError(ValueError):
    """An option outside its range: the message names the option and the range."""

class RawMotion:
    """A motion exactly as a file holds it (native units and axes, NaN gaps)."""
    def __init__(self, positions: npt.ArrayLike, rate_hz: float, names: Sequence[str] | None = None,
                 unit: Literal["m", "cm", "mm"] = "m", up_axis: str = "y") -> None: ...
    @property
    def positions(self) -> FloatArray:
        """frames x points x 3, in `unit`, the file's axes, NaN where missing (read-only view)."""
    @property
    def rate_hz(self) -> float: ...
    @property
    def frames(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def unit(self) -> Literal["m", "cm", "mm"]: ...
    @property
    def unit_stated(self) -> bool: ...
    @property
    def up_axis(self) -> str: ...
    @property
    def up_axis_stated(self) -> bool: ...
    @property
    def source(self) -> str: ...
    @property
    def format(self) -> str: ...
    @property
    def first_time_s(self) -> float: ...
    @property
    def audio_offset_s(self) -> float: ...
    @property
    def audio_path(self) -> str: ...
    @property
    def facts(self) -> list[tuple[str, str]]: ...
    @property
    def warnings(self) -> list[str]: ...
    def describe(self) -> dict:
        """The file as stored: exactly what `keypose info` prints."""

class Motion:
    """A prepared motion: metres, right-handed, y up; immutable."""
    @property
    def positions(self) -> FloatArray:
        """frames x markers x 3, metres, y up (read-only view, no copy)."""
    @property
    def rate_hz(self) -> float:
        """Frames per second, Hz."""
    @property
    def frames(self) -> int: ...
    @property
    def markers(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def valid(self) -> npt.NDArray[np.bool_]:
        """Per frame: used (not frozen, nothing missing). A copy."""
    @property
    def status(self) -> npt.NDArray[np.uint8]:
        """Per frame: 0 valid, 1 frozen, 2 missing (read-only view)."""
    @property
    def times_s(self) -> FloatArray:
        """Time of each frame, s."""
    @property
    def centres_m(self) -> FloatArray:
        """Body centre of each frame, frames x 3, metres."""
    @property
    def valid_frames(self) -> int: ...
    @property
    def duration_s(self) -> float:
        """Length of the take, frames / rate_hz, s."""
    @property
    def last_frame_s(self) -> float:
        """Time of the last frame, (frames - 1) / rate_hz, s."""
    @property
    def source(self) -> str: ...
    @property
    def format(self) -> str: ...
    @property
    def source_unit(self) -> Literal["m", "cm", "mm"]: ...
    @property
    def source_up_axis(self) -> str: ...
    @property
    def up_axis(self) -> str: ...
    @property
    def up_axis_detected(self) -> bool: ...
    @property
    def centre_markers(self) -> list[int]: ...
    @property
    def heading_pair(self) -> tuple[int, int] | None: ...
    @property
    def dropped_points(self) -> list[str]: ...
    @property
    def filled_samples(self) -> int: ...
    @property
    def audio_path(self) -> str: ...
    @property
    def audio_offset_s(self) -> float: ...
    @property
    def warnings(self) -> list[str]: ...
    def __len__(self) -> int: ...

def read_motion(path: PathLike, *, rate_hz: float = 0.0, asf: PathLike | None = None, take: str = "",
                dance_clock: Literal["span", "nominal"] = "span", frozen_min_frames: int = 2,
                up_axis: str | None = None,
                gap_fill: Literal["none", "linear", "cubic"] = "cubic", max_gap_s: float = 0.25,
                lowpass_hz: float = 0.0, centre: Names = "", heading: Names = "") -> Motion:
    """Reads any supported motion (dance folder, .c3d, .bvh, .amc, .trc, .csv, .fbx, .gltf, .glb, .dae) and prepares it."""

def read_raw_motion(path: PathLike, rate_hz: float = 0.0, asf: PathLike | None = None,
                    take: str = "") -> RawMotion:
    """Reads a motion as stored, without preparation."""

def prepare(raw: RawMotion, *, frozen_min_frames: int = 2, up_axis: str | None = None,
            gap_fill: Literal["none", "linear", "cubic"] = "cubic", max_gap_s: float = 0.25,
            lowpass_hz: float = 0.0, centre: Names = "", heading: Names = "") -> Motion:
    """Prepares a RawMotion as read_motion does."""

def write_motion(path: PathLike, motion: Motion | RawMotion) -> list[str]:
    """Writes .trc, .c3d or .csv by extension, atomically; returns warnings."""

class Candidate:
    """A pause candidate."""
    def __init__(self, frame: int, time_s: float, source: Literal["global", "local", "both"] = "both",
                 energy_global_m_s: float = 0.0, energy_local_m_s: float = 0.0) -> None: ...
    @property
    def frame(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def source(self) -> Literal["global", "local", "both"]: ...
    @property
    def energy_global_m_s(self) -> float: ...
    @property
    def energy_local_m_s(self) -> float: ...

class Pauses:
    """Energies E_G, E_L (m/s) and pause candidates."""
    @property
    def energy_global_m_s(self) -> FloatArray: ...
    @property
    def energy_local_m_s(self) -> FloatArray: ...
    @property
    def threshold_global_m_s(self) -> float: ...
    @property
    def threshold_local_m_s(self) -> float: ...
    @property
    def velocity_half_window_frames(self) -> int: ...
    @property
    def minimum_half_window_frames(self) -> int: ...
    @property
    def minima_global(self) -> int: ...
    @property
    def minima_local(self) -> int: ...
    @property
    def candidates(self) -> list[Candidate]: ...
    @property
    def candidate_frames(self) -> npt.NDArray[np.uint64]: ...
    @property
    def warnings(self) -> list[str]: ...

def find_pauses(motion: Motion, *, energy: Literal["speed", "vector"] = "speed",
                threshold_quantile: float = 0.5, threshold_m_s: float | None = None,
                velocity_window_s: float = 0.2, minimum_half_window_s: float = 0.1,
                weights: PathLike | Sequence[float] | None = None,
                weights_preset: Literal["uniform", "extremities"] | None = None,
                default_weight: float = 1.0) -> Pauses:
    """E_G, E_L (eqs. 2-3, m/s) and the pause candidates."""

def marker_velocities(motion: Motion, half_window_frames: int) -> FloatArray:
    """Marker velocities, frames x markers x 3, m/s."""

class Beats:
    """Tempo and beat times of a song."""
    @property
    def tempo_bpm(self) -> float: ...
    @property
    def period_s(self) -> float: ...
    @property
    def phase_s(self) -> float: ...
    @property
    def beats_s(self) -> FloatArray: ...
    @property
    def downbeats_s(self) -> FloatArray: ...
    @property
    def beats_per_bar(self) -> int: ...
    @property
    def tempo_curve(self) -> FloatArray:
        """Rows (time_s, bpm)."""
    @property
    def confidence(self) -> float: ...
    @property
    def onset(self) -> npt.NDArray[np.float32]: ...
    @property
    def onset_rate_hz(self) -> float: ...
    @property
    def onset_start_s(self) -> float: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def mode(self) -> Literal["dynamic", "constant"]: ...
    @property
    def warnings(self) -> list[str]: ...
    def to_dict(self) -> dict:
        """Exactly what `keypose beats --format json` prints."""

def track_beats(source: PathLike | npt.ArrayLike, rate_hz: float | None = None, *,
                min_bpm: float = 40.0, max_bpm: float = 250.0, tempo_hint_bpm: float = 0.0,
                constant_tempo: bool = False) -> Beats:
    """Beats of an audio file, or of a signal (samples, or samples x channels) at rate_hz (Hz)."""

class Keypose:
    @property
    def frame(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def beat_s(self) -> float: ...
    @property
    def candidates(self) -> list[int]: ...

class Keyposes:
    @property
    def keyposes(self) -> list[Keypose]: ...
    @property
    def frames(self) -> npt.NDArray[np.uint64]: ...
    @property
    def times_s(self) -> FloatArray: ...
    @property
    def window_s(self) -> float: ...
    @property
    def beats_in_motion(self) -> int: ...
    @property
    def beats_without_candidate(self) -> int: ...
    @property
    def beats_on_invalid_frames(self) -> int: ...
    @property
    def beats_sharing_a_frame(self) -> int: ...
    def __len__(self) -> int: ...

def select_keyposes(motion: Motion, beats_s: npt.ArrayLike, candidates: Pauses | Sequence[Candidate], *,
                    window_s: float = 0.1) -> Keyposes:
    """A candidate within window_s (s) of a beat (motion time, s) makes that beat a keypose."""

class PoseFrames:
    @property
    def space(self) -> PoseSpace: ...
    @property
    def frames(self) -> int: ...
    @property
    def dims(self) -> int: ...
    @property
    def data(self) -> FloatArray:
        """frames x dims pose vectors, metres."""
    @property
    def root_m(self) -> FloatArray: ...
    @property
    def heading_rad(self) -> FloatArray: ...
    def to_world(self, poses: npt.ArrayLike) -> FloatArray:
        """frames x dims poses -> frames x markers x 3 world coordinates, metres."""

def pose_frames(motion: Motion, pose: PoseSpace = "heading") -> PoseFrames: ...

def beat_align_score(positions: npt.ArrayLike, rate_hz: float, beats_s: npt.ArrayLike,
                     variant: Literal["fact", "bailando"] = "fact",
                     score_rate: float | Literal["native"] = 60.0) -> float | None:
    """The Beat Align Score (FACT / AIST++ or Bailando) of frames x points x 3 finite positions at
    rate_hz against music beats (motion time, s); scored at score_rate (60: AIST++'s, resampled by a
    natural cubic spline; "native": rate_hz). None, with a UserWarning, where the reference fails."""

def beat_alignment(positions: npt.ArrayLike, rate_hz: float, beats_s: npt.ArrayLike,
                   score_rate: float | Literal["native"] = 60.0) -> dict[str, object]:
    """Both Beat Align Scores with what they came from: bas_fact, bas_bailando (None where
    undefined), score_rate_hz, motion_rate_hz, resampled, frames, points, joint_set, beats_s,
    motion_beats_fact, motion_beats_bailando, music_beats_fact, music_beats_bailando (frame arrays),
    warnings."""

class Basis:
    """A PCA basis (eqs. 7-11)."""
    @staticmethod
    def fit(poses: PoseFrames, frames: npt.ArrayLike) -> Basis: ...
    @property
    def dims(self) -> int: ...
    @property
    def fitted_frames(self) -> int: ...
    @property
    def rank(self) -> int:
        """Components the fitted frames determine (at most fitted_frames - 1)."""
    @property
    def mean(self) -> FloatArray: ...
    @property
    def eigenvalues_m2(self) -> FloatArray: ...
    @property
    def components(self) -> FloatArray: ...
    def contribution(self, d: int) -> float: ...
    def project(self, poses: PoseFrames | npt.ArrayLike, d: int) -> FloatArray: ...
    def reconstruct(self, latent: npt.ArrayLike) -> FloatArray: ...

class BasisResult:
    @property
    def name(self) -> str: ...
    @property
    def frames(self) -> npt.NDArray[np.uint64]: ...
    @property
    def eigenvalues_m2(self) -> FloatArray: ...
    @property
    def contribution(self) -> FloatArray:
        """rho(1..5)."""
    @property
    def error_total_m(self) -> float: ...
    @property
    def mean_marker_error_m(self) -> float: ...
    @property
    def mean_marker_error_at_keyposes_m(self) -> float: ...
    @property
    def error_frames(self) -> int: ...
    @property
    def dim(self) -> int:
        """The dimension evaluated: the one asked, at most the basis's rank."""
    @property
    def rank(self) -> int: ...
    @property
    def latent(self) -> FloatArray:
        """frames x dim, metres."""
    @property
    def reconstruction_m(self) -> FloatArray | None:
        """frames x markers x 3, metres; None when not kept."""

class Reduction:
    @property
    def pose(self) -> PoseSpace: ...
    @property
    def dim(self) -> int: ...
    @property
    def keypose(self) -> BasisResult | None: ...
    @property
    def uniform(self) -> BasisResult | None: ...
    @property
    def all_frames(self) -> BasisResult | None: ...
    @property
    def warnings(self) -> list[str]: ...

def uniform_frames(motion: Motion, m: int) -> npt.NDArray[np.uint64]: ...
def reduce(motion: Motion, keypose_frames: npt.ArrayLike, *, pose: PoseSpace = "heading",
           dim: int = 3) -> Reduction: ...
def evaluate(motion: Motion, poses: PoseFrames, basis: Basis, frames: npt.ArrayLike, dim: int,
             keypose_frames: npt.ArrayLike = (), name: str = "custom") -> BasisResult: ...

class AudioFacts(TypedDict):
    path: str
    format: str
    rate_hz: float
    channels: int
    duration_s: float
    offset_s: float

class Analysis:
    """Everything one analysis computed."""
    @property
    def result(self) -> dict:
        """The dict of result.json."""
    @property
    def motion(self) -> Motion: ...
    @property
    def pauses(self) -> Pauses: ...
    @property
    def beats(self) -> Beats: ...
    @property
    def beats_s(self) -> FloatArray:
        """Beats in motion time, s."""
    @property
    def keyposes(self) -> Keyposes: ...
    @property
    def reduction(self) -> Reduction: ...
    @property
    def keypose_basis(self) -> BasisResult | None: ...
    @property
    def uniform_basis(self) -> BasisResult | None: ...
    @property
    def all_frames_basis(self) -> BasisResult | None: ...
    @property
    def audio(self) -> AudioFacts: ...
    @property
    def warnings(self) -> list[str]: ...
    def write(self, out_dir: PathLike, report: Literal["html", "none"] = "html",
              report_audio: Literal["embed", "link", "none"] = "embed",
              figures: Literal["none", "svg"] = "none") -> list[str]: ...

def analyze(motion: PathLike | Motion, audio: PathLike | None = None, *,
            rate_hz: float = 0.0, asf: PathLike | None = None, take: str = "",
            dance_clock: Literal["span", "nominal"] = "span", audio_offset_s: float | None = None,
            sync: Literal["auto", "off"] = "auto", sync_search_s: float = 0.0,
            sync_max_drift: float = 0.03, beat_level: Literal["auto", "music"] = "auto",
            window_centre: Literal["beat", "dancer"] = "beat",
            frozen_min_frames: int = 2, up_axis: str | None = None,
            gap_fill: Literal["none", "linear", "cubic"] = "cubic", max_gap_s: float = 0.25,
            lowpass_hz: float = 0.0, centre: Names = "", heading: Names = "",
            energy: Literal["speed", "vector"] = "speed", threshold_quantile: float = 0.5,
            threshold_m_s: float | None = None, velocity_window_s: float = 0.2,
            minimum_half_window_s: float = 0.1, weights: PathLike | Sequence[float] | None = None,
            weights_preset: Literal["uniform", "extremities"] | None = None,
            default_weight: float = 1.0, min_bpm: float = 40.0, max_bpm: float = 250.0,
            tempo_hint_bpm: float = 0.0, constant_tempo: bool = False, window_s: float = 0.1,
            pose: PoseSpace = "heading", dim: int = 3, classes: int = 0) -> dict:
    """The method end to end: exactly the dict of result.json."""

def analysis(motion: PathLike | Motion, audio: PathLike | None = None, *,
             rate_hz: float = 0.0, asf: PathLike | None = None, take: str = "",
             dance_clock: Literal["span", "nominal"] = "span", audio_offset_s: float | None = None,
             sync: Literal["auto", "off"] = "auto", sync_search_s: float = 0.0,
             sync_max_drift: float = 0.03, beat_level: Literal["auto", "music"] = "auto",
             window_centre: Literal["beat", "dancer"] = "beat",
             frozen_min_frames: int = 2, up_axis: str | None = None,
             gap_fill: Literal["none", "linear", "cubic"] = "cubic", max_gap_s: float = 0.25,
             lowpass_hz: float = 0.0, centre: Names = "", heading: Names = "",
             energy: Literal["speed", "vector"] = "speed", threshold_quantile: float = 0.5,
             threshold_m_s: float | None = None, velocity_window_s: float = 0.2,
             minimum_half_window_s: float = 0.1, weights: PathLike | Sequence[float] | None = None,
             weights_preset: Literal["uniform", "extremities"] | None = None,
             default_weight: float = 1.0, min_bpm: float = 40.0, max_bpm: float = 250.0,
             tempo_hint_bpm: float = 0.0, constant_tempo: bool = False, window_s: float = 0.1,
             pose: PoseSpace = "heading", dim: int = 3, classes: int = 0) -> Analysis:
    """As analyze(), with everything as objects and arrays."""

class RetimeKnots(TypedDict):
    source_s: FloatArray
    target_s: FloatArray

def retime(input: PathLike, *, to: PathLike | None = None, tempo_bpm: float | None = None,
           start_beat: int | None = None, truncate: bool = False, out_rate_hz: float = 0.0,
           audio: PathLike | None = None, out: PathLike | None = None,
           report: Literal["html", "none"] = "html", **options: object) -> dict:
    """A dance moved onto other music beat for beat (keypose retime): the retimed motion as
    stored (positions frames x points x 3, the input's unit), rate_hz, audio_offset_s,
    source_frames, knots and keyposes (RetimeKnots), tempo_ratio, start_beat, warnings, written."""

def vocabulary(*analyses: PathLike, classes: int = 0, out: PathLike | None = None) -> dict:
    """One pose vocabulary of analysed dances (keypose vocabulary): the dict its --out FILE
    holds: markers, dances (sequence, hit, missed, dropped_markers, scale, pattern), vocabulary
    (classes: id, label, medoid_frame, members, spread_m, …) and warnings."""
def compare(ref: PathLike, other: PathLike, *, out: PathLike | None = None,
            align: Literal["auto", "beats", "dtw"] = "auto", ref_audio: PathLike | None = None,
            other_audio: PathLike | None = None, dtw_band_s: float = 8.0) -> dict:
    """One performance against another (keypose compare): compare.json as a dict (keyposes,
    summary, alignment, normalisation, ref, other, warnings); with out, writes compare.json and
    compare.html."""

def analyze_defaults() -> dict[str, object]:
    """{option: default} of analyze()'s keyword options."""

__all__: list[str]

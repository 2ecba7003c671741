"""keypose: keyposes of a dance and a low-dimensional representation built from them.

Perera, Kudoh, Shiratori, Ikeuchi, "Low-dimensional Representation for Dance Motion Based on
Keyposes". The compiled module ``keypose._keypose`` does the work (the C++ library); this package
re-exports it. Units: metres, seconds, Hz, BPM. See docs/python.md.

    import keypose
    result = keypose.analyze("DANCE_C_4")           # the dict of result.json
    a = keypose.analysis("DANCE_C_4")               # the same, plus arrays
    a.keypose_basis.latent                          # frames x d, metres
"""

from ._keypose import (  # noqa: F401  (the public API)
    Analysis,
    Basis,
    BasisResult,
    Beats,
    Candidate,
    InputError,
    Keypose,
    Keyposes,
    Motion,
    OptionError,
    Pauses,
    PoseFrames,
    RawMotion,
    Reduction,
    __version__,
    analysis,
    analyze,
    analyze_defaults,
    beat_align_score,
    beat_alignment,
    compare,
    evaluate,
    find_pauses,
    marker_velocities,
    pose_frames,
    prepare,
    read_motion,
    read_raw_motion,
    reduce,
    retime,
    select_keyposes,
    track_beats,
    uniform_frames,
    vocabulary,
    write_motion,
)

__all__ = [
    "Analysis", "Basis", "BasisResult", "Beats", "Candidate", "InputError", "Keypose", "Keyposes",
    "Motion", "OptionError", "Pauses", "PoseFrames", "RawMotion", "Reduction", "__version__",
    "analysis", "analyze", "analyze_defaults", "beat_align_score", "beat_alignment", "compare", "evaluate", "find_pauses",
    "marker_velocities", "pose_frames", "prepare", "read_motion", "read_raw_motion", "reduce", "retime",
    "select_keyposes",
    "track_beats", "uniform_frames", "vocabulary", "write_motion",
]

#!/usr/bin/env python3
"""Independent check of the Beat Align Scores (docs/method.md, "Alignment scores") on the real
shared dances: NumPy/SciPy (Debian's python3-scipy) written here from the two definitions, against
`keypose score --format json` at 60 Hz and at the motion's native rate.

Usage: bas_crosscheck.py KEYPOSE_BINARY DATA_DIR [DANCE ...]
  ($KEYPOSE_TEST_DATA, when set, replaces DATA_DIR.) Needs the `keypose` Python module on
  PYTHONPATH (the build's python/ folder) for the prepared positions: keypose.read_motion(dance)
  prepares exactly as `keypose score` does with its default options (the same library call), and
  `keypose score` reports the clock it scored on (motion_rate_hz, after the sync) and the music
  beats it used (beats_s, motion time). Prints "SKIPPED: ..." when the data, SciPy or the module
  is absent.

What is recomputed here, from the definitions only:
  * resampling to 60 Hz: scipy.interpolate.CubicSpline(bc_type="natural") per coordinate through
    (k / rate, p_k), evaluated at i / 60 for every i with i / 60 <= (T - 1) / rate;
  * missing samples (none expected after preparation): np.interp per coordinate;
  * music beats: frames round-half-away-from-zero(t * rate), distinct, in [0, T) (FACT) or
    [0, T - 1) (Bailando);
  * FACT: velocity zero at t = 0, per-joint norms summed, argrelextrema(np.less, order=10),
    mean over motion beats of exp(-d^2 / (2 * 3^2)) to the nearest music beat; 0 without motion beat;
  * Bailando: per-joint speeds (T - 1 of them) averaged over joints, gaussian_filter1d(sigma=5,
    mode="reflect", truncate=4), argrelextrema(np.less) (order 1), mean over music beats of
    exp(-d^2 / 18) to the nearest motion beat.
Both scores must agree to 1e-9 and the motion- and music-beat counts exactly; the Python binding
keypose.beat_align_score on the same positions must give the CLI's numbers. Exits 1 otherwise.
"""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np

try:
    from scipy.interpolate import CubicSpline
    from scipy.ndimage import gaussian_filter1d
    from scipy.signal import argrelextrema
except ImportError:
    print("SKIPPED: python3-scipy is not installed (scripts/install-deps installs it)")
    sys.exit(0)

try:
    import keypose
except ImportError as e:
    print(f"SKIPPED: the keypose Python module is not importable ({e}): build it (KEYPOSE_PYTHON=ON)")
    sys.exit(0)

# The asked agreement. Both sides compute in double precision; the scores are means of
# exp(-d^2 / 18) over integer d, so they differ only if a motion beat differs, which the counts
# check separately.
TOLERANCE = 1e-9
DANCES = ["DANCE_C_2", "DANCE_C_4", "DANCE_R_2", "DANCE_R_3", "DANCE_W_1", "DANCE_W_3"]


def frames_at(beats_s, rate_hz, limit):
    x = np.asarray(beats_s, dtype=float) * rate_hz
    k = np.sign(x) * np.floor(np.abs(x) + 0.5)  # C's round: half away from zero
    k = k[(k >= 0) & (k < limit)].astype(np.int64)
    return np.unique(k)


def resample(positions, rate_hz, out_hz):
    frames = positions.shape[0]
    last = (frames - 1) / rate_hz
    n = int(np.floor(last * out_hz)) + 1
    while n / out_hz <= last:
        n += 1
    while n > 1 and (n - 1) / out_hz > last:
        n -= 1
    assert (n - 1) / out_hz <= last < n / out_hz
    knots = np.arange(frames) / rate_hz
    spline = CubicSpline(knots, positions.reshape(frames, -1), axis=0, bc_type="natural")
    return spline(np.arange(n) / out_hz).reshape(n, positions.shape[1], 3)


def fill(positions):
    p = positions.reshape(positions.shape[0], -1).copy()
    idx = np.arange(p.shape[0])
    for c in range(p.shape[1]):
        ok = np.isfinite(p[:, c])
        if not ok.all():
            p[:, c] = np.interp(idx, idx[ok], p[ok, c])
    return p.reshape(positions.shape)


def fact(joints, beats_s, rate_hz):
    velocity = np.zeros_like(joints)
    velocity[1:] = joints[1:] - joints[:-1]
    envelope = np.sum(np.linalg.norm(velocity, axis=2), axis=1)
    motion = argrelextrema(envelope, np.less, axis=0, order=10)[0]
    music = frames_at(beats_s, rate_hz, joints.shape[0])
    if len(motion) == 0:
        return 0.0, motion, music
    scores = [np.exp(-np.min(np.abs(music - m)) ** 2 / 2 / 3 ** 2) for m in motion]
    return sum(scores) / len(scores), motion, music


def bailando(joints, beats_s, rate_hz):
    speed = np.mean(np.sqrt(np.sum((joints[1:] - joints[:-1]) ** 2, axis=2)), axis=1)
    smooth = gaussian_filter1d(speed, 5, mode="reflect", truncate=4.0)
    motion = argrelextrema(smooth, np.less)[0]
    music = frames_at(beats_s, rate_hz, len(smooth))
    score = sum(np.exp(-np.min((motion - b) ** 2) / 2 / 9) for b in music) / len(music)
    return score, motion, music


def score_cli(cli, dance, *extra):
    proc = subprocess.run([cli, "score", str(dance), "--format", "json", *extra], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"keypose score {dance} {' '.join(extra)} exited {proc.returncode}: {proc.stderr}")
    return json.loads(proc.stdout)


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    cli = sys.argv[1]
    data = pathlib.Path(os.environ.get("KEYPOSE_TEST_DATA") or sys.argv[2])
    names = sys.argv[3:] or DANCES
    dances = [data / "dance" / n for n in names if (data / "dance" / n).is_dir()]
    if not dances:
        print(f"SKIPPED: no shared dance under {data / 'dance'} (set KEYPOSE_TEST_DATA or lay out ../shared/data)")
        return 0
    failures = []
    worst = {"bas_fact": 0.0, "bas_bailando": 0.0}
    for dance in dances:
        motion = keypose.read_motion(dance)
        positions = np.array(motion.positions, dtype=float)
        missing = int(np.count_nonzero(~np.isfinite(positions)))
        positions = fill(positions)
        for mode in ("60", "native"):
            out = score_cli(cli, dance, "--score-rate", mode)
            rate = out["motion_rate_hz"]
            beats = np.array(out["beats_s"], dtype=float)
            if mode == "native":
                joints, score_rate = positions, rate
            else:
                joints, score_rate = resample(positions, rate, 60.0), 60.0
            ok = (out["score_rate_hz"] == score_rate and out["frames"] == joints.shape[0]
                  and out["points"] == joints.shape[1] and out["filled_samples"] == missing)
            if not ok:
                failures.append(f"{dance.name} {mode}: rate/frames/points/filled {out['score_rate_hz']}/"
                                f"{out['frames']}/{out['points']}/{out['filled_samples']}, expected "
                                f"{score_rate}/{joints.shape[0]}/{joints.shape[1]}/{missing}")
            f_score, f_motion, f_music = fact(joints, beats, score_rate)
            b_score, b_motion, b_music = bailando(joints, beats, score_rate)
            for key, mine, motion_beats, music_beats in (("bas_fact", f_score, f_motion, f_music),
                                                         ("bas_bailando", b_score, b_motion, b_music)):
                variant = key.split("_")[1]
                theirs = out[key]
                diff = abs(theirs - mine) if theirs is not None else float("inf")
                worst[key] = max(worst[key], diff)
                counts = (out[f"motion_beats_{variant}"], out[f"music_beats_{variant}"])
                if diff > TOLERANCE or counts != (len(motion_beats), len(music_beats)):
                    failures.append(f"{dance.name} {mode} {key}: keypose {theirs} ({counts[0]} motion, {counts[1]} "
                                    f"music beats), scipy {mine} ({len(motion_beats)}, {len(music_beats)})")
                binding = keypose.beat_align_score(positions, rate, beats, variant=variant,
                                                   score_rate="native" if mode == "native" else 60.0)
                if binding is None or abs(binding - theirs) > TOLERANCE:
                    failures.append(f"{dance.name} {mode} {key}: keypose.beat_align_score {binding}, CLI {theirs}")
            print(f"{dance.name:10s} {mode:>6s} Hz: T {joints.shape[0]:5d}, J {joints.shape[1]:2d}, "
                  f"{len(f_music):3d} beats; FACT {f_score:.6f} ({len(f_motion)} motion beats), "
                  f"Bailando {b_score:.6f} ({len(b_motion)}); keypose {out['bas_fact']:.6f} / "
                  f"{out['bas_bailando']:.6f}")
    print("largest difference: " + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

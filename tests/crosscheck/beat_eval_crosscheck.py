#!/usr/bin/env python3
"""Independent check of keypose's beat-evaluation measures against mir_eval (Debian's
python3-mir-eval), through the CLI's JSON output (`keypose beats --eval ... --format json`).

Usage:
  beat_eval_crosscheck.py KEYPOSE_BINARY random [SEED]
      Generates annotation files itself (seeded: steady, drifting and swung tempi) and perturbed
      estimates of each (jitter, deletions, insertions, tempo doubling / halving, off-beat,
      constant offsets — among them the ±70 ms window edges —, tempo scaling, empty and
      one-beat lists, duplicates), scores them with `keypose beats --eval DIR --from-beats` and
      with mir_eval, and compares.
  beat_eval_crosscheck.py KEYPOSE_BINARY shared DATA_DIR
      ($KEYPOSE_TEST_DATA, when set, replaces DATA_DIR.) Tracks every DATA_DIR/beats/*.wav with `keypose beats`, scores the beats against the
      annotations with mir_eval, and compares with `keypose beats --eval` on the same files.
      Prints "SKIPPED: ..." (ctest's skip marker) when DATA_DIR/beats is absent.

Every measure must agree to 1e-9 (absolute) and the beat counts exactly; exits 1 otherwise. It
prints the largest difference seen per measure. The random cases must also cover each measure's
range (some values strictly inside (0, 1)), so that the check cannot pass vacuously.
"""
import json
import os
import subprocess
import sys
import tempfile
import warnings

import numpy as np

try:
    import mir_eval.beat as mb
except ImportError:
    print("SKIPPED: python3-mir-eval is not installed (scripts/install-deps installs it)")
    sys.exit(0)

# Both sides compute in double precision, with the same operations in the same order; the
# differences seen are 0 or a few ulps. 1e-9 is the agreement asked of the implementation.
TOLERANCE = 1e-9
MEASURES = ["f_measure", "cemgil", "cmlc", "cmlt", "amlc", "amlt", "p_score"]


def mir_eval_scores(reference, estimated):
    """The mir_eval numbers our JSON reports, with mir_eval's own defaults."""
    ref = mb.trim_beats(np.asarray(reference, dtype=np.float64))
    est = mb.trim_beats(np.asarray(estimated, dtype=np.float64))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # empty / one-beat lists warn
        cmlc, cmlt, amlc, amlt = mb.continuity(ref, est)
        return {
            "f_measure": mb.f_measure(ref, est),
            "cemgil": mb.cemgil(ref, est)[0],
            "cmlc": cmlc, "cmlt": cmlt, "amlc": amlc, "amlt": amlt,
            "p_score": mb.p_score(ref, est),
            "reference_beats": len(ref),
            "estimated_beats": len(est),
        }


def write_beats(path, beats):
    # repr() is the shortest decimal that reads back as the same double: both sides see the
    # same numbers.
    with open(path, "w") as f:
        f.writelines(repr(float(t)) + "\n" for t in beats)


def read_beats(path):
    beats = []
    with open(path) as f:
        for line in f:
            line = line.split("#")[0].replace(",", " ").split()
            if line:
                beats.append(float(line[0]))
    return beats


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"FAILED: {' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}")
    return p.stdout


def compare(cases, ours, label):
    """cases: name -> (reference, estimated); ours: name -> our JSON row. Returns failures."""
    failures = 0
    worst = {m: 0.0 for m in MEASURES}
    for name, (reference, estimated) in sorted(cases.items()):
        theirs = mir_eval_scores(reference, estimated)
        row = ours[name]
        for m in MEASURES:
            d = abs(row[m] - theirs[m])
            worst[m] = max(worst[m], d)
            if not d <= TOLERANCE:
                failures += 1
                print(f"MISMATCH {label} {name} {m}: keypose {row[m]!r} mir_eval {theirs[m]!r}")
        for m in ("reference_beats", "estimated_beats"):
            if row[m] != theirs[m]:
                failures += 1
                print(f"MISMATCH {label} {name} {m}: keypose {row[m]} mir_eval {theirs[m]}")
    print(f"{label}: {len(cases)} cases; largest |keypose - mir_eval|: " +
          ", ".join(f"{m} {worst[m]:.1e}" for m in MEASURES))
    return failures


def random_reference(rng):
    """An annotation: 8-60 s of beats at 40-240 BPM, steady, drifting or swung, starting 0-3 s."""
    period = 60.0 / rng.uniform(40.0, 240.0)
    duration = rng.uniform(8.0, 60.0)
    kind = rng.integers(3)
    t = rng.uniform(0.0, 3.0)
    beats = []
    k = 0
    while t < duration:
        beats.append(t)
        if kind == 0:
            step = period
        elif kind == 1:  # tempo drifting by up to ±15 % over the song
            step = period * (1.0 + 0.15 * np.sin(2 * np.pi * t / duration))
        else:  # swung: long-short pairs, and human timing noise
            step = period * (1.2 if k % 2 == 0 else 0.8) + rng.normal(0.0, 0.004)
        t += max(step, 0.05)
        k += 1
    # Annotations are written to the millisecond, as the real ones are.
    return sorted(set(np.round(beats, 3).tolist()))


def perturb(rng, ref, kind):
    r = np.asarray(ref)
    if kind == "identity":
        return r.tolist()
    if kind == "jitter":
        return np.sort(r + rng.normal(0.0, rng.choice([0.005, 0.02, 0.05, 0.08]), r.size)).tolist()
    if kind == "delete":
        keep = rng.random(r.size) > rng.uniform(0.05, 0.5)
        return r[keep].tolist()
    if kind == "insert":
        extra = rng.uniform(r.min(), r.max(), rng.integers(1, max(2, r.size // 3)))
        return np.sort(np.concatenate([r, extra])).tolist()
    if kind == "double":
        mid = (r[1:] + r[:-1]) / 2.0
        return np.sort(np.concatenate([r, mid + rng.normal(0.0, 0.01, mid.size)])).tolist()
    if kind == "half":
        return r[rng.integers(2)::2].tolist()
    if kind == "offbeat":
        return ((r[1:] + r[:-1]) / 2.0).tolist()
    if kind == "offset":
        # The window edges (±70 ms F-measure; continuity's 17.5 % of the interval) are where a
        # different floating-point test would disagree.
        return (r + rng.choice([-0.25, -0.1, -0.08, -0.07, -0.06, -0.03, 0.03, 0.06, 0.07,
                                0.08, 0.1, 0.105, 0.25])).tolist()
    if kind == "scale":  # a slightly wrong tempo, anchored at the first beat
        return (r[0] + (r - r[0]) * rng.choice([0.97, 0.99, 1.01, 1.03, 1.5, 2.0 / 3.0])).tolist()
    if kind == "mixed":
        e = r[rng.random(r.size) > 0.2] + rng.normal(0.0, 0.03)
        e = np.concatenate([e, rng.uniform(r.min(), r.max(), 3)])
        return np.sort(e + rng.normal(0.0, 0.01, e.size)).tolist()
    if kind == "duplicates":
        i = rng.integers(r.size, size=4)
        return np.sort(np.concatenate([r, r[i]])).tolist()
    if kind == "empty":
        return []
    if kind == "one":
        late = r[r >= 5.0]
        return [float(late[0] if late.size else r[-1])]
    if kind == "early":  # everything before the 5-s skip
        return [t for t in r.tolist() if t < 5.0] or [1.0, 2.0]
    raise ValueError(kind)


KINDS = ["identity", "jitter", "delete", "insert", "double", "half", "offbeat", "offset",
         "scale", "mixed", "duplicates", "empty", "one", "early"]


def random_check(cli, seed):
    rng = np.random.default_rng(seed)
    cases = {}
    with tempfile.TemporaryDirectory(prefix="keypose-eval-crosscheck-") as tmp:
        ann_dir = os.path.join(tmp, "annotations")
        est_dir = os.path.join(tmp, "estimates")
        os.mkdir(ann_dir)
        os.mkdir(est_dir)
        songs = 30
        for s in range(songs):
            ref = random_reference(rng)
            for kind in KINDS:
                # Several draws of the random perturbations, one of the deterministic ones.
                draws = 3 if kind in ("jitter", "delete", "insert", "offset", "scale",
                                      "mixed") else 1
                for d in range(draws):
                    name = f"s{s:02d}_{kind}_{d}"
                    est = perturb(rng, ref, kind)
                    cases[name] = (ref, est)
                    write_beats(os.path.join(ann_dir, name + ".beats"), ref)
                    write_beats(os.path.join(est_dir, name + ".txt"), est)
        # A one-beat annotation (continuity and P-score are 0, F and Cemgil defined).
        cases["one_annotation_0"] = ([6.0], [6.0, 6.5, 7.0])
        write_beats(os.path.join(ann_dir, "one_annotation_0.beats"), [6.0])
        write_beats(os.path.join(est_dir, "one_annotation_0.txt"), [6.0, 6.5, 7.0])
        names = sorted(cases)
        out = run([cli, "beats", "--eval", ann_dir, "--from-beats", "--format", "json"] +
                  [os.path.join(est_dir, n + ".txt") for n in names])
    ours = {row["name"]: row for row in json.loads(out)["files"]}
    if sorted(ours) != names:
        sys.exit("FAILED: keypose did not report every case")
    failures = compare(cases, ours, f"random (seed {seed})")
    # The cases must span each measure's range, or the comparison proves little.
    for m in MEASURES:
        inside = sum(1 for r in ours.values() if 0.05 < r[m] < 0.95)
        ones = sum(1 for r in ours.values() if r[m] == 1.0)
        zeros = sum(1 for r in ours.values() if r[m] == 0.0)
        if inside < 20 or ones < 5 or zeros < 5:
            failures += 1
            print(f"WEAK {m}: only {inside} values inside (0.05, 0.95), {ones} ones, {zeros} zeros")
    return failures


def shared_check(cli, data_dir):
    beats_dir = os.path.join(data_dir, "beats")
    if not os.path.isdir(beats_dir):
        print(f"SKIPPED: shared beat set {beats_dir} not found "
              "(set KEYPOSE_TEST_DATA or lay out ../shared/data)")
        return 0
    wavs = sorted(os.path.join(beats_dir, f) for f in os.listdir(beats_dir) if f.endswith(".wav"))
    if not wavs:
        print(f"SKIPPED: no .wav in {beats_dir}")
        return 0
    ours = {r["name"]: r for r in
            json.loads(run([cli, "beats", "--eval", beats_dir, "--format", "json"] + wavs))["files"]}
    cases = {}
    for wav in wavs:
        name = os.path.splitext(os.path.basename(wav))[0]
        estimated = [float(x) for x in run([cli, "beats", wav]).split()]
        cases[name] = (read_beats(os.path.join(beats_dir, name + ".beats")), estimated)
    failures = compare(cases, ours, "shared set (our tracker vs annotations)")
    mean = {m: np.mean([ours[n][m] for n in cases]) for m in MEASURES}
    print("shared set mean: " + ", ".join(f"{m} {v:.4f}" for m, v in mean.items()))
    return failures


def main():
    if len(sys.argv) < 3 or sys.argv[2] not in ("random", "shared"):
        sys.exit(__doc__)
    cli = sys.argv[1]
    if sys.argv[2] == "random":
        failures = random_check(cli, int(sys.argv[3]) if len(sys.argv) > 3 else 20240611)
    else:
        if len(sys.argv) < 4:
            sys.exit(__doc__)
        failures = shared_check(cli, os.environ.get("KEYPOSE_TEST_DATA") or sys.argv[3])
    if failures:
        print(f"FAILED: {failures} disagreements with mir_eval")
        sys.exit(1)
    print("OK: keypose agrees with mir_eval")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Independent check of keypose's reduction numbers (numpy, written apart from the C++ code).

Usage: pca_crosscheck.py RESULT_DIR DANCE_DIR

Reads the dance folder itself (world = skeletons + center, cm -> m), finds the frozen frames
itself, builds the pose vectors of the pose space named in result.json, fits the keypose, uniform
and all-frames PCA bases with numpy's eigh, and compares the contribution ratios, the three error
measures and the uniform frames with RESULT_DIR/result.json. Exits 1 on any mismatch.
"""
import json
import sys

import numpy as np

# Relative tolerance: both sides compute in double precision; sums over ~2000 frames of norms
# agree to ~1e-12 relative, eigen-decompositions of different libraries to ~1e-10.
REL_TOL = 1e-7


def frozen_runs(records):
    """1 for every record in a run of >= 2 bit-identical consecutive records."""
    n = len(records)
    same = np.zeros(n, bool)
    if n > 1:
        eq = np.all(records[1:].view(np.uint64) == records[:-1].view(np.uint64),
                    axis=tuple(range(1, records.ndim)))
        same[1:] |= eq
        same[:-1] |= eq
    return same


def main():
    result_dir, dance_dir = sys.argv[1], sys.argv[2]
    res = json.load(open(f"{result_dir}/result.json"))
    doc = json.load(open(f"{dance_dir}/skeletons.json"))
    centre = np.array(doc["center"], dtype=np.float64)
    skel = np.array(doc["skeletons"], dtype=np.float64)
    world_cm = skel + centre[:, None, :]
    frozen = frozen_runs(world_cm) | frozen_runs(centre) | frozen_runs(skel)
    valid = ~frozen
    world = world_cm * 0.01
    frames, markers, _ = world.shape
    assert res["frames"] == frames, "frame count"
    assert res["input"]["motion"]["valid_frames"] == int(valid.sum()), "valid frames"

    root = 0.5 * (world[:, 7] + world[:, 16])
    space = res["pose_space"]
    if space == "world":
        pose = world.copy()
    else:
        pose = world - root[:, None, :]
        if space == "heading":
            right = world[:, 16] - world[:, 7]
            heading = np.arctan2(right[:, 2], -right[:, 0])  # facing = up x right = (r_z, 0, -r_x)
            a = -heading
            c, s = np.cos(a), np.sin(a)
            x, z = pose[..., 0].copy(), pose[..., 2].copy()
            pose[..., 0] = c[:, None] * x + s[:, None] * z
            pose[..., 2] = -s[:, None] * x + c[:, None] * z
    P = pose.reshape(frames, -1)
    d = res["dim"]
    keyframes = np.array([k["frame"] for k in res["keyposes"]], dtype=int)
    valid_idx = np.nonzero(valid)[0]
    m = len(keyframes)
    # The C++ side rounds half away from zero: floor(x + 0.5) for x >= 0.
    uniform = valid_idx[np.floor(np.arange(m) * (len(valid_idx) - 1) / (m - 1) + 0.5).astype(int)]
    bases = {"keypose": keyframes, "uniform": uniform, "all_frames": valid_idx}

    failures = []

    def close(name, mine, theirs):
        if not np.isclose(mine, theirs, rtol=REL_TOL, atol=1e-12):
            failures.append(f"{name}: numpy {mine!r}, keypose {theirs!r}")

    for name, fr in bases.items():
        theirs = res["pca"][name]
        if name == "uniform" and list(theirs["frames_used"]) != [int(f) for f in fr]:
            failures.append("uniform frames differ")
        X = P[fr]
        mean = X.mean(axis=0)
        cov = (X - mean).T @ (X - mean) / (len(fr) - 1)
        lam, vec = np.linalg.eigh(cov)
        lam, vec = lam[::-1].clip(min=0), vec[:, ::-1]
        rho = np.cumsum(lam)[:5] / lam.sum()
        for i in range(5):
            close(f"{name}.contribution[{i}]", rho[i], theirs["contribution"][i])
        W = vec[:, :d].T
        recon = (P - mean) @ W.T @ W + mean
        diff = (recon - P)[valid]
        close(f"{name}.error_total_m", np.linalg.norm(diff, axis=1).sum(), theirs["error_total_m"])
        per_marker = np.linalg.norm(diff.reshape(len(diff), markers, 3), axis=2)
        close(f"{name}.mean_marker_error_m", per_marker.mean(), theirs["mean_marker_error_m"])
        kd = np.linalg.norm((recon - P)[keyframes].reshape(m, markers, 3), axis=2)
        close(f"{name}.mean_marker_error_at_keyposes_m", kd.mean(),
              theirs["mean_marker_error_at_keyposes_m"])

    if failures:
        print("\n".join(failures))
        return 1
    print(f"pca crosscheck ok: {space} space, d = {d}, {m} keyposes, {len(valid_idx)} valid frames")
    return 0


if __name__ == "__main__":
    sys.exit(main())

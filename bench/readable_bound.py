"""Upper bounds on recall: how many markers of a set any detector could read at all.

Each visible marker's cells are read with its TRUE corners (no segmentation, no corner error)
and the true black/white threshold (midway between the means of its true black and white
cells): the mean of the middle half of each cell, 20 samples per cell side. Three readers:

- strict: every border cell reads black and the code is the closest of the dictionary
  (all ids and rotations) within the dictionary's correction capacity;
- capacity: the same, border cells not looked at;
- likelihood: the code (any id, any rotation) that correlates best with the cell means,
  however far it is: no capacity, so on real scenes it would read clutter as markers.

A detector that decodes within the correction capacity cannot exceed `capacity`, whatever its
segmentation and corners.
  bench/.venv/bin/python bench/readable_bound.py bench/out/suite/degraded_1080 [...]
"""
import os
import sys

import cv2
import numpy as np

SAMPLES = 20  # per cell side in the warped marker

_codes = {}


def dictionary(name):
    """(marker size, [bits of id k as an n×n int array], correction capacity)."""
    if name not in _codes:
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        n = d.markerSize
        bits = [cv2.aruco.Dictionary.getBitsFromByteList(d.bytesList[i:i + 1], n).astype(int)
                for i in range(d.bytesList.shape[0])]
        _codes[name] = (n, np.array(bits), d.maxCorrectionBits)
    return _codes[name]


def cell_means(img, corners, cells):
    """Mean of the middle half of each cell of the marker whose corners (TL, TR, BR, BL,
    OpenCV pixel convention) are given."""
    s = SAMPLES * cells
    dst = np.array([[-0.5, -0.5], [s - 0.5, -0.5], [s - 0.5, s - 0.5], [-0.5, s - 0.5]], np.float32)
    h = cv2.getPerspectiveTransform(np.asarray(corners, np.float32), dst)
    warp = cv2.warpPerspective(img, h, (s, s), flags=cv2.INTER_LINEAR)
    q = SAMPLES // 4
    return warp.reshape(cells, SAMPLES, cells, SAMPLES)[:, q:SAMPLES - q, :, q:SAMPLES - q].mean(axis=(1, 3))


def read_marker(img, m):
    """(strict, capacity, likelihood) for one truth marker."""
    n, codes, tau = dictionary(m["dict"])
    mean = cell_means(img, m["corners"], n + 2)
    inner = mean[1:-1, 1:-1]
    want = codes[m["id"]]
    full = np.zeros((n + 2, n + 2), int)
    full[1:-1, 1:-1] = want
    thr = (mean[full == 1].mean() + mean[full == 0].mean()) / 2
    bits = (inner > thr).astype(int)
    errs = int((bits != want).sum())
    # Distance to every other code and rotation (the true code's other rotations included).
    rot = np.stack([np.rot90(codes, r, axes=(1, 2)) for r in range(4)], axis=1)
    dist = (rot != bits).sum(axis=(2, 3))
    dist[m["id"], 0] = 10 ** 6
    closest = errs <= tau and errs < dist.min()
    border = np.concatenate([mean[0], mean[-1], mean[1:-1, 0], mean[1:-1, -1]])
    strict = closest and bool((border <= thr).all())
    z = inner - inner.mean()
    cc = rot - rot.mean(axis=(2, 3), keepdims=True)
    score = (cc * z).sum(axis=(2, 3))
    k, r = np.unravel_index(np.argmax(score), score.shape)
    return strict, closest, bool(k == m["id"] and r == 0)


def bounds(set_dir, truth):
    """{'markers', 'strict', 'capacity', 'likelihood'} counts over the set's visible markers."""
    out = {"markers": 0, "strict": 0, "capacity": 0, "likelihood": 0}
    for t in truth:
        vis = [m for m in t["markers"] if m["visible"]]
        if not vis:
            continue
        path = os.path.join(set_dir, t["file"])
        img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if img is None:
            sys.exit(f"{path}: cannot read the image")
        img = img.astype(np.float32)
        for m in vis:
            s, c, lk = read_marker(img, m)
            out["markers"] += 1
            out["strict"] += s
            out["capacity"] += c
            out["likelihood"] += lk
    return out


def main():
    import json
    for set_dir in sys.argv[1:]:
        with open(os.path.join(set_dir, "truth.jsonl")) as f:
            truth = [json.loads(line) for line in f if line.strip()]
        b = bounds(set_dir, truth)
        n = max(b["markers"], 1)
        print(f"{os.path.basename(set_dir):<14} {b['markers']:>4} markers; readable with the true corners: "
              f"strict {b['strict'] / n:.3f}, within capacity {b['capacity'] / n:.3f}, "
              f"max likelihood {b['likelihood'] / n:.3f}")


if __name__ == "__main__":
    main()

"""Our EPnP against OpenCV's on the same problems (crates/pose/examples/pnp_compare.rs writes
them): rotation error (rad) and relative translation error against the truth, per point count
and noise level, median / 95th percentile / worst, and how many each got wrong (> 0.1 rad).

    cargo run --release -p tagtrail-pose --example pnp_compare > bench/out/pnp.json
    bench/.venv/bin/python bench/pnp_compare.py bench/out/pnp.json
"""

import json
import sys
from collections import defaultdict

import cv2
import numpy as np


def errors(rvec, tvec, truth_r, truth_t):
    r, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))
    rt, _ = cv2.Rodrigues(np.asarray(truth_r, dtype=np.float64))
    # The angle of R^T R_truth from its rotation vector (arccos of the trace loses half the digits).
    angle = np.linalg.norm(cv2.Rodrigues(r.T @ rt)[0])
    t = np.asarray(tvec).ravel()
    tt = np.asarray(truth_t)
    return float(angle), float(np.linalg.norm(t - tt) / np.linalg.norm(tt))


def summary(v):
    v = np.asarray(v)
    return f"median {np.median(v):.1e}  p95 {np.percentile(v, 95):.1e}  worst {v.max():.1e}  >0.1 rad: {(v > 0.1).sum()}"


def main(path):
    cases = json.load(open(path))
    groups = defaultdict(lambda: {"ours_r": [], "cv_r": [], "ours_t": [], "cv_t": []})
    for c in cases:
        g = groups[(c["n"], c["sigma_px"])]
        obj = np.asarray(c["object"], dtype=np.float64).reshape(-1, 3)
        img = np.asarray(c["image"], dtype=np.float64).reshape(-1, 2)
        ok, rv, tv = cv2.solvePnP(obj, img, np.eye(3), None, flags=cv2.SOLVEPNP_EPNP)
        cr, ct = errors(rv, tv, c["rvec"], c["tvec"]) if ok else (np.pi, np.inf)
        orr, ot = (
            errors(c["ours_rvec"], c["ours_tvec"], c["rvec"], c["tvec"])
            if c["ours_rvec"] is not None
            else (np.pi, np.inf)
        )
        g["ours_r"].append(orr)
        g["cv_r"].append(cr)
        g["ours_t"].append(ot)
        g["cv_t"].append(ct)
    print(f"OpenCV {cv2.__version__}; {len(cases)} problems; rotation error, rad")
    for (n, s), g in sorted(groups.items()):
        print(f"n {n:2d}  sigma {s} px  ours:   {summary(g['ours_r'])}")
        print(f"                   OpenCV: {summary(g['cv_r'])}")
        print(f"   translation, relative: ours median {np.median(g['ours_t']):.1e}, OpenCV {np.median(g['cv_t']):.1e}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench/out/pnp.json")

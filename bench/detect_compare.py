#!/usr/bin/env python3
"""Compare tagtrail's detector with OpenCV's (and locus-tag's, when installed) on a rendered
suite with exact truth. Usage: detect_compare.py SUITE_DIR TAGTRAIL_BINARY"""
import json
import os
import subprocess
import sys
import time

import cv2
import numpy as np

import readable_bound

MATCH_PX = 3.0  # a detection matches a truth marker of the same dict/id within this mean corner distance


def load_truth(set_dir):
    with open(os.path.join(set_dir, "truth.jsonl")) as f:
        return [json.loads(l) for l in f if l.strip()]


def run_tagtrail(binary, set_dir, truth, threads):
    """Returns {file: [(dict, id, corners)]}, per-image ms (single thread), wall ms/frame."""
    groups = {}
    for t in truth:
        groups.setdefault(tuple(t["dicts"]), []).append(os.path.join(set_dir, t["file"]))
    out, ms = {}, []
    wall = 0.0
    for dicts, files in groups.items():
        cmd = [binary, "detect", "--threads", str(threads), "--json", "-"] + (["--config", os.environ["TT_CONFIG"]] if os.environ.get("TT_CONFIG") else [])
        for d in dicts:
            cmd += ["--dict", d]
        t0 = time.perf_counter()
        res = subprocess.run(cmd + files, capture_output=True, text=True, check=False)
        wall += time.perf_counter() - t0
        if res.returncode not in (0, 1):
            sys.exit(f"tagtrail failed: {res.stderr}")
        doc = json.loads(res.stdout)
        for e in doc["images"]:
            out[os.path.basename(e["file"])] = [(m["dict"], m["id"], np.array(m["corners"])) for m in e["markers"]]
            ms.append(e["ms"])
    return out, ms, wall * 1e3 / len(truth)


def opencv_dict(name):
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def run_opencv(set_dir, truth, threads):
    """Returns {file: [(dict, id, corners)]}, per-image detection ms, and the wall time per
    frame of the whole loop including PNG decoding (comparable with tagtrail's CLI wall)."""
    cv2.setNumThreads(threads)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detectors = {}
    out, ms = {}, []
    w0 = time.perf_counter()
    for t in truth:
        img = cv2.imread(os.path.join(set_dir, t["file"]), cv2.IMREAD_GRAYSCALE)
        found = []
        t0 = time.perf_counter()
        for d in t["dicts"]:
            if d not in detectors:
                detectors[d] = cv2.aruco.ArucoDetector(opencv_dict(d), params)
            corners, ids, _ = detectors[d].detectMarkers(img)
            if ids is not None:
                found += [(d, int(i), c.reshape(4, 2).astype(float)) for i, c in zip(ids.flatten(), corners)]
        ms.append((time.perf_counter() - t0) * 1e3)
        out[t["file"]] = found
    return out, ms, (time.perf_counter() - w0) * 1e3 / len(truth)


LOCUS_FAMILIES = {
    "DICT_4X4_50": "ArUco4x4_50",
    "DICT_6X6_250": "ArUco6x6_250",
    "DICT_APRILTAG_36h11": "AprilTag36h11",
    "DICT_ARUCO_MIP_36h12": "ArUcoMip36h12",
}


def run_locus(set_dir, truth, threads):
    """locus-tag on the images whose dictionaries it supports; its corners put pixel centres
    at +0.5, so 0.5 px is subtracted. Returns (truth subset, found, ms, wall) or None."""
    try:
        import locus
    except ImportError:
        return None
    subset = [t for t in truth if all(d in LOCUS_FAMILIES for d in t["dicts"])]
    if not subset:
        return None
    detectors = {}
    out, ms = {}, []
    w0 = time.perf_counter()
    for t in subset:
        img = cv2.imread(os.path.join(set_dir, t["file"]), cv2.IMREAD_GRAYSCALE)
        key = tuple(t["dicts"])
        if key not in detectors:
            fams = [getattr(locus.TagFamily, LOCUS_FAMILIES[d]) for d in key]
            detectors[key] = locus.Detector(families=fams, threads=threads)
        t0 = time.perf_counter()
        b = detectors[key].detect(img)
        ms.append((time.perf_counter() - t0) * 1e3)
        names = {LOCUS_FAMILIES[d]: d for d in key}
        dict_of = (lambda i: key[0]) if len(key) == 1 else None
        out[t["file"]] = [(dict_of(i), int(i), np.asarray(c, dtype=float) - 0.5) for i, c in zip(b.ids, b.corners)]
        del names
    return subset, out, ms, (time.perf_counter() - w0) * 1e3 / len(subset)


def evaluate(truth, found):
    n_true = n_hit = n_fp = 0
    errs = []
    for t in truth:
        dets = list(found.get(t["file"], []))
        vis = [m for m in t["markers"] if m["visible"]]
        n_true += len(vis)
        used = set()
        for m in vis:
            tc = np.array(m["corners"])
            best = None
            for k, (d, i, c) in enumerate(dets):
                if k in used or d != m["dict"] or i != m["id"]:
                    continue
                e = np.linalg.norm(c - tc, axis=1)
                if e.mean() < MATCH_PX and (best is None or e.mean() < best[1].mean()):
                    best = (k, e)
            if best:
                used.add(best[0])
                n_hit += 1
                errs += list(best[1])
        # Detections of markers that are in the truth but not fully visible are not false.
        for k, (d, i, c) in enumerate(dets):
            if k in used:
                continue
            partial = any(m["dict"] == d and m["id"] == i for m in t["markers"] if not m["visible"])
            if not partial:
                n_fp += 1
    e = np.array(errs) if errs else np.array([np.nan])
    return {
        "recall": n_hit / n_true if n_true else float("nan"),
        "truth": n_true,
        "fp": n_fp,
        "rmse": float(np.sqrt(np.mean(e ** 2))),
        "median": float(np.median(e)),
        "p95": float(np.percentile(e, 95)),
    }


def main():
    suite, binary = sys.argv[1], sys.argv[2]
    cores = os.cpu_count() or 1
    print(f"OpenCV {cv2.__version__}, {cores} cores; corner errors in px against the exact truth")
    print("ms 1T: median detection time per frame on one thread (decoding excluded);")
    print("ms allT: wall time per frame of the whole batch on all cores, PNG decoding included")
    hdr = f"{'set':<14} {'detector':<9} {'recall':>7} {'FP':>4} {'RMSE':>6} {'median':>7} {'p95':>6} {'ms 1T':>8} {'ms allT':>8}"
    print(hdr)
    print("-" * len(hdr))
    ratios = []
    for name in sorted(os.listdir(suite)):
        set_dir = os.path.join(suite, name)
        if not os.path.isfile(os.path.join(set_dir, "truth.jsonl")):
            continue
        truth = load_truth(set_dir)
        tt, tt_ms, _ = run_tagtrail(binary, set_dir, truth, 1)
        _, _, tt_wall = run_tagtrail(binary, set_dir, truth, cores)
        cv, cv_ms, _ = run_opencv(set_dir, truth, 1)
        _, _, cv_wall = run_opencv(set_dir, truth, cores)
        rows = [("tagtrail", evaluate(truth, tt), np.median(tt_ms), tt_wall),
                ("opencv", evaluate(truth, cv), np.median(cv_ms), cv_wall)]
        lo = run_locus(set_dir, truth, 1)
        if lo is not None and all(len(t["dicts"]) == 1 for t in lo[0]):
            lo_all = run_locus(set_dir, truth, cores)
            sub, found, lo_ms, _ = lo
            label = "locus" if len(sub) == len(truth) else f"locus*"
            rows.append((label, evaluate(sub, found), np.median(lo_ms), lo_all[3]))
        for det, m, t1, ta in rows:
            print(f"{name:<14} {det:<9} {m['recall']:>7.3f} {m['fp']:>4d} {m['rmse']:>6.3f} {m['median']:>7.3f} {m['p95']:>6.3f} {t1:>8.2f} {ta:>8.2f}")
        b = readable_bound.bounds(set_dir, truth)
        if b["markers"]:
            n = b["markers"]
            print(f"{name:<14} {'readable':<9} {b['capacity'] / n:>7.3f}   (true corners: strict {b['strict'] / n:.3f}, "
                  f"within capacity {b['capacity'] / n:.3f}, max likelihood {b['likelihood'] / n:.3f})")
        ratios.append((name, rows[0][2] / rows[1][2], rows[0][3] / rows[1][3]))
    print("locus* = locus-tag on the images of the dictionaries it supports (not DICT_ARUCO_ORIGINAL)")
    print("readable = recall bound: markers whose cells read right with their true corners "
          "(bench/readable_bound.py)")
    print()
    print("time ratio tagtrail/OpenCV (lower is better):")
    for name, r1, ra in ratios:
        print(f"  {name:<14} single thread {r1:5.2f}x   all threads {ra:5.2f}x")


if __name__ == "__main__":
    main()

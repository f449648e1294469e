"""Chessboard detection time, tagtrail against OpenCV's findChessboardCorners (and with
cornerSubPix 11x11), back to back on the same images: per image the minimum of REPS runs,
ROUNDS rounds alternating the two, so both see the same machine load.

Usage: calib_time.py TIME_BINARY COLS ROWS IMAGES... [--reps 15] [--rounds 3]
TIME_BINARY is target/release/examples/chessboard_time.
"""
import os
import subprocess
import sys
import time

import cv2
import numpy as np

CRIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


def opencv_min(path, cols, rows, reps):
    g = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    find, full = float("inf"), float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        ok, c = cv2.findChessboardCorners(g, (cols, rows))
        t1 = time.perf_counter()
        if ok:
            cv2.cornerSubPix(g, c, (11, 11), (-1, -1), CRIT)
        t2 = time.perf_counter()
        find, full = min(find, (t1 - t) * 1e3), min(full, (t2 - t) * 1e3)
    return find, full


def main():
    args = sys.argv[1:]
    reps, rounds = 15, 3
    if "--reps" in args:
        i = args.index("--reps"); reps = int(args[i + 1]); del args[i:i + 2]
    if "--rounds" in args:
        i = args.index("--rounds"); rounds = int(args[i + 1]); del args[i:i + 2]
    binary, cols, rows, paths = args[0], int(args[1]), int(args[2]), args[3:]
    print(f"OpenCV {cv2.__version__}, threads {cv2.getNumThreads()}; load {os.getloadavg()}")
    ours = {p: float("inf") for p in paths}
    cvf = {p: float("inf") for p in paths}
    cvs = {p: float("inf") for p in paths}
    for r in range(rounds):
        out = subprocess.run([binary, str(cols), str(rows), str(reps), *paths],
                             check=True, capture_output=True, text=True).stdout
        for line in out.splitlines():
            p, ms, n = line.rsplit(" ", 2)
            ours[p] = min(ours[p], float(ms))
            if int(n) != cols * rows:
                print(f"  {os.path.basename(p)}: tagtrail found no board")
        for p in paths:
            f, s = opencv_min(p, cols, rows, reps)
            cvf[p], cvs[p] = min(cvf[p], f), min(cvs[p], s)
        m = lambda d: float(np.mean(list(d.values())))
        print(f"  after round {r + 1}: tagtrail {m(ours):.3f} ms, OpenCV find {m(cvf):.3f} ms,"
              f" find + cornerSubPix {m(cvs):.3f} ms (mean over images of the min so far)")
    print(f"  {'image':<16} {'tagtrail':>9} {'cv find':>9} {'cv +subpix':>11}")
    for p in paths:
        print(f"  {os.path.basename(p):<16} {ours[p]:>9.3f} {cvf[p]:>9.3f} {cvs[p]:>11.3f}")
    print(f"load after {os.getloadavg()}")


if __name__ == "__main__":
    main()

"""Side-by-side calibration comparison of tagtrail and OpenCV on the same images.

Usage: calib.py TAGTRAIL_BINARY PHOTO_DIR OUT_DIR   (OUT_DIR/synth holds the rendered set)
Run through bench/calib.sh, which renders the set and builds the binary.
"""
import glob
import json
import os
import subprocess
import sys
import time

import cv2
import numpy as np

CRIT = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)


def opencv_corners(paths, cols, rows):
    """findChessboardCorners + cornerSubPix(11x11) as in OpenCV's calibration sample."""
    found, times, total = {}, [], []
    for p in paths:
        g = cv2.imread(p, cv2.IMREAD_GRAYSCALE)
        t = time.perf_counter()
        ok, c = cv2.findChessboardCorners(g, (cols, rows))
        times.append((time.perf_counter() - t) * 1e3)
        if ok:
            found[p] = cv2.cornerSubPix(g, c, (11, 11), (-1, -1), CRIT)
        total.append((time.perf_counter() - t) * 1e3)
    return found, (times, total), g.shape[::-1]


def opencv_calibrate(found, cols, rows, square, size, flags=0):
    objp = np.zeros((cols * rows, 3), np.float32)
    objp[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    obj = [objp] * len(found)
    img = list(found.values())
    k0 = np.eye(3) if flags & cv2.CALIB_FIX_ASPECT_RATIO else None
    rms, k, d, _, _ = cv2.calibrateCamera(obj, img, size, k0, None, flags=flags)
    return rms, k, d.ravel()


def tagtrail(binary, paths, cols, rows, square, out, extra=()):
    cam, rep = os.path.join(out, "camera.yml"), os.path.join(out, "report.json")
    cmd = [binary, "calibrate", "chessboard", "--cols", str(cols), "--rows", str(rows),
           "--square", str(square), "-o", cam, "--json", rep, *extra, *paths]
    subprocess.run(cmd, check=True, stderr=subprocess.DEVNULL)
    r = json.load(open(rep))
    fs = cv2.FileStorage(cam, cv2.FILE_STORAGE_READ)  # OpenCV reads our camera file
    k, d = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat().ravel()
    return r, k, d


def model_difference(k_true, d_true, k_est, d_est, size, step=16):
    """Largest pixel distance over a grid of the image between where the true and the
    estimated camera put the same ray. The grid has a point every `step` px and on the last
    row and column (pixel w-1, h-1), so it reaches all four image corners."""
    grid = lambda n: np.unique(np.r_[np.arange(0, n, step), n - 1])
    xs, ys = np.meshgrid(grid(size[0]), grid(size[1]))
    q = np.stack([xs.ravel(), ys.ravel()], 1).astype(np.float64).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)
    rays = cv2.undistortPoints(q, k_true, d_true, R=None, P=None, criteria=crit).reshape(-1, 2)
    p = np.hstack([rays, np.ones((len(rays), 1))])
    q2, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), k_est, d_est)
    return float(np.linalg.norm(q2.reshape(-1, 2) - q.reshape(-1, 2), axis=1).max())


def row(name, a, b, fmt="{:.4f}"):
    print(f"  {name:<34} {fmt.format(a):>14} {fmt.format(b):>14}")


def main():
    binary, photo_dir, out = sys.argv[1:4]
    print(f"OpenCV {cv2.__version__}")
    paths = sorted(glob.glob(os.path.join(photo_dir, "left*.jpg")))
    if paths:
        found, times, size = opencv_corners(paths, 9, 6)
        rms, k, d = opencv_calibrate(found, 9, 6, 0.025, size)
        rms_a, k_a, d_a = opencv_calibrate(found, 9, 6, 0.025, size, cv2.CALIB_FIX_ASPECT_RATIO)
        pub = cv2.FileStorage(os.path.join(photo_dir, "left_intrinsics.yml"), cv2.FILE_STORAGE_READ)
        f_pub = pub.getNode("camera_matrix").mat()[0, 0]
        ours, ko, _ = tagtrail(binary, paths, 9, 6, 0.025, out)
        par, kp, _ = tagtrail(binary, paths, 9, 6, 0.025, out, ["--opencv-window", "--no-reject"])
        par_a, kpa, _ = tagtrail(binary, paths, 9, 6, 0.025, out, ["--opencv-window", "--no-reject", "--fix-aspect-ratio"])
        print(f"\nReal: {len(paths)} photos of a 9x6 chessboard ({photo_dir})")
        print(f"  {'':<34} {'OpenCV':>14} {'tagtrail':>14}")
        row("boards found", len(found), par["frames_used"], "{:d}")
        row("find ms / image (mean)", float(np.mean(times[0])), ours["detect_ms_per_image"], "{:.2f}")
        row("find + cornerSubPix ms / image", float(np.mean(times[1])), ours["detect_ms_per_image"], "{:.2f}")
        print("  -- OpenCV's 11x11 window, no rejection (parity) --")
        row("fx", k[0, 0], kp[0, 0])
        row("fy", k[1, 1], kp[1, 1])
        row("RMS px", rms, par["rms"])
        row("fx, fixed aspect", k_a[0, 0], kpa[0, 0])
        row("RMS px, fixed aspect", rms_a, par_a["rms"])
        print(f"  fx differs by {abs(kp[0,0]-k[0,0])/k[0,0]*100:.4f}% (target 0.1%), fy by {abs(kp[1,1]-k[1,1])/k[1,1]*100:.4f}%,"
              f" RMS by {abs(par['rms']-rms):.4f} px (target 0.02)")
        print(f"  fixed aspect vs left_intrinsics.yml ({f_pub:.3f}): OpenCV {abs(k_a[0,0]-f_pub)/f_pub*100:.3f}%,"
              f" tagtrail {abs(kpa[0,0]-f_pub)/f_pub*100:.3f}% (target 0.2%)")
        print("  -- tagtrail defaults (window capped at 0.45 x spacing, outlier rejection) --")
        row("fx", k[0, 0], ko[0, 0])
        row("fy", k[1, 1], ko[1, 1])
        row("RMS px", rms, ours["rms"])
        row("corners rejected", 0, ours["corners_rejected"], "{:d}")
    synth = os.path.join(out, "synth")
    truth = json.load(open(os.path.join(synth, "truth.json")))
    kt = np.array([[truth["fx"], 0, truth["cx"]], [0, truth["fy"], truth["cy"]], [0, 0, 1.0]])
    dt = np.array(truth["distortion"], np.float64)
    spaths = sorted(glob.glob(os.path.join(synth, "view*.png")))
    cols, rows, sq = truth["cols"], truth["rows"], truth["square"]
    found, times, size = opencv_corners(spaths, cols, rows)
    rms, k, d = opencv_calibrate(found, cols, rows, sq, size)
    ours, ko, do = tagtrail(binary, spaths, cols, rows, sq, out)
    print(f"\nSynthetic: {len(spaths)} rendered views, {size[0]}x{size[1]}, true fx {truth['fx']} fy {truth['fy']}")
    print(f"  {'':<34} {'OpenCV':>14} {'tagtrail':>14}")
    row("boards found", len(found), ours["frames_used"], "{:d}")
    row("find ms / image (mean)", float(np.mean(times[0])), ours["detect_ms_per_image"], "{:.2f}")
    row("find + cornerSubPix ms / image", float(np.mean(times[1])), ours["detect_ms_per_image"], "{:.2f}")
    row("fx error %", abs(k[0, 0] - kt[0, 0]) / kt[0, 0] * 100, abs(ko[0, 0] - kt[0, 0]) / kt[0, 0] * 100)
    row("fy error %", abs(k[1, 1] - kt[1, 1]) / kt[1, 1] * 100, abs(ko[1, 1] - kt[1, 1]) / kt[1, 1] * 100)
    row("principal point error px", float(np.hypot(k[0, 2] - kt[0, 2], k[1, 2] - kt[1, 2])),
        float(np.hypot(ko[0, 2] - kt[0, 2], ko[1, 2] - kt[1, 2])))
    row("RMS px", rms, ours["rms"])
    mo, mt = model_difference(kt, dt, k, d, size), model_difference(kt, dt, ko, do, size)
    row("max model difference px", mo, mt)
    print(f"  tagtrail / OpenCV model difference: {mt / mo:.2f} (target <= 0.5)")


if __name__ == "__main__":
    main()

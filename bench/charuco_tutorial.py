"""OpenCV's four ChArUco tutorial views (../shared/data/opencv-aruco-tutorial) calibrated by
OpenCV and by tagtrail's corners, against the published params/tutorial_camera_charuco.yml
(flags 0), with the corner-by-corner differences:
  cargo build --release -p tagtrail-calib --example charuco_corners
  bench/.venv/bin/python bench/charuco_tutorial.py
OpenCV rows: CharucoDetector (local homography) + calibrateCamera; the tutorial's pipeline
(calibrate_camera_charuco.cpp: calibrate from the marker corners, interpolate with that camera,
calibrate); cv2.calibrateCamera on tagtrail's corners (default and CharucoConfig::opencv()).
"""
import glob
import json
import os
import subprocess
import tempfile

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "..", "shared", "data", "opencv-aruco-tutorial")
BIN = os.path.join(ROOT, "target", "release", "examples", "charuco_corners")
LAYOUT = """name = "opencv tutorial charuco"
dictionary = "DICT_6X6_250"
size = [0.2, 0.28]
[charuco]
squares_x = 5
squares_y = 7
square = 0.04
marker = 0.02
"""


def main():
    paths = sorted(glob.glob(os.path.join(DATA, "charuco_calibration", "img_0*.jpg")))
    dic = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_6X6_250)
    board = cv2.aruco.CharucoBoard((5, 7), 0.04, 0.02, dic)
    fs = cv2.FileStorage(os.path.join(DATA, "params", "tutorial_camera_charuco.yml"), cv2.FILE_STORAGE_READ)
    ky = fs.getNode("camera_matrix").mat()
    print(f"OpenCV {cv2.__version__}; published: fx {ky[0,0]:.2f} fy {ky[1,1]:.2f} cx {ky[0,2]:.2f} cy {ky[1,2]:.2f}"
          f" rms {fs.getNode('avg_reprojection_error').real():.4f} flags {int(fs.getNode('flags').real())}")
    imgs = [cv2.imread(p, cv2.IMREAD_GRAYSCALE) for p in paths]
    size = imgs[0].shape[::-1]
    markers = [cv2.aruco.ArucoDetector(dic).detectMarkers(g)[:2] for g in imgs]
    cc = board.getChessboardCorners()

    def as_dict(corners, ids):
        return {int(i): c for c, i in zip(corners.reshape(-1, 2), ids.ravel())}

    def calibrate(views):
        obj = [cc[sorted(v)].astype(np.float32) for v in views]
        img = [np.array([v[k] for k in sorted(v)], np.float32).reshape(-1, 1, 2) for v in views]
        rms, k, _, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
        return rms, k

    def row(name, views, ref=None):
        rms, k = calibrate(views)
        e = [abs(k[0, 0] / ky[0, 0] - 1), abs(k[1, 1] / ky[1, 1] - 1), abs(k[0, 2] / ky[0, 2] - 1), abs(k[1, 2] / ky[1, 2] - 1)]
        extra = ""
        if ref is not None:
            d = np.concatenate([[np.linalg.norm(v[i] - r[i]) for i in v if i in r] for v, r in zip(views, ref)])
            extra = f" | corners vs OpenCV's: mean {d.mean():.3f} max {d.max():.3f} px"
        print(f"  {name:<44} fx {k[0,0]:7.2f} fy {k[1,1]:7.2f} cx {k[0,2]:6.2f} cy {k[1,2]:6.2f} rms {rms:.4f}"
              f" | off {e[0]*100:.2f} {e[1]*100:.2f} {e[2]*100:.2f} {e[3]*100:.2f} %{extra}")

    det = cv2.aruco.CharucoDetector(board)
    hom = [as_dict(*det.detectBoard(g, markerCorners=m[0], markerIds=m[1])[:2]) for g, m in zip(imgs, markers)]
    row("OpenCV CharucoDetector + calibrateCamera", hom)
    grid = cv2.aruco.Board(board.getObjPoints(), dic, board.getIds())
    obj, img = zip(*[grid.matchImagePoints(m[0], m[1]) for m in markers])
    _, ka, da, _, _ = cv2.calibrateCamera(list(obj), list(img), size, None, None)
    params = cv2.aruco.CharucoParameters()
    params.cameraMatrix, params.distCoeffs = ka, da
    det2 = cv2.aruco.CharucoDetector(board, params)
    tut = [as_dict(*det2.detectBoard(g, markerCorners=m[0], markerIds=m[1])[:2]) for g, m in zip(imgs, markers)]
    row("OpenCV tutorial pipeline (approx. calib)", tut, hom)
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(LAYOUT)
    for name, opts in [("tagtrail corners (default)", []), ("tagtrail corners (CharucoConfig::opencv)", ["--opencv"])]:
        out = subprocess.run([BIN, *opts, f.name, *paths], capture_output=True, text=True, check=True).stdout
        ours = [{c["id"]: np.array([c["x"], c["y"]]) for c in v["corners"]} for v in json.loads(out)]
        row(name, ours, hom)
    os.unlink(f.name)


if __name__ == "__main__":
    main()

"""Writes opencv_camera.xml and opencv_camera.yml with OpenCV's own cv2.FileStorage (the
fixture of tests/opencv_files.rs): the same camera in both forms.

    bench/.venv/bin/python crates/io/tests/data/make_opencv_camera.py
"""

import os

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
K = np.array([[1402.123456789012, 0, 959.75], [0, 1403.5, 541.25], [0, 0, 1]], dtype=np.float64)
D = np.array([[0.1123456789, -0.2345678901, 1.234e-3, -5.67e-4, 0.0789]], dtype=np.float64)

for ext in ("xml", "yml"):
    fs = cv2.FileStorage(os.path.join(HERE, f"opencv_camera.{ext}"), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 1920)
    fs.write("image_height", 1080)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", D)
    fs.write("avg_reprojection_error", 0.3141592653589793)
    fs.release()

#!/usr/bin/env bash
# Calibration benchmark, tagtrail against OpenCV (findChessboardCorners + cornerSubPix(11x11)
# + calibrateCamera) on the same images, side by side:
#   1. OpenCV's 13 real left*.jpg photos (../shared/data/opencv-chessboard-9x6): fx, fy, RMS,
#      detection time; with and without CALIB_FIX_ASPECT_RATIO; against left_intrinsics.yml.
#   2. 20 rendered views through a known distorted camera: focal and principal point errors and
#      the largest difference between the true and the estimated model over the image.
#   bash bench/calib.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/bench/venv.sh"
out="$root/bench/out/calib"
mkdir -p "$out"
cargo build --release -p tagtrail --manifest-path "$root/Cargo.toml"
cargo run --release -p tagtrail-calib --example render_chessboard_set --manifest-path "$root/Cargo.toml" -- "$out/synth"
"$root/bench/.venv/bin/python" "$root/bench/calib.py" "$root/target/release/tagtrail" "$root/../shared/data/opencv-chessboard-9x6" "$out"

#!/usr/bin/env bash
# Detection benchmark: renders the fixed suite with our renderer, runs tagtrail and OpenCV's
# ArucoDetector (CORNER_REFINE_SUBPIX) on the same files, and prints recall, false positives,
# corner errors against the exact truth and time per frame, side by side.
#   bash bench/detect.sh [--quick]
#   bash bench/detect.sh --holdout 1000   # also 1000 held-out clutter images (rendered alone)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/bench/venv.sh"
suite="$root/bench/out/suite"
cargo build --release -p tagtrail --manifest-path "$root/Cargo.toml"
cargo run --release -p tagtrail-detect --example bench_suite --manifest-path "$root/Cargo.toml" -- "$suite" "$@"
"$root/bench/.venv/bin/python" "$root/bench/detect_compare.py" "$suite" "$root/target/release/tagtrail"

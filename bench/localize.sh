#!/usr/bin/env bash
# Video → trace benchmark, tagtrail against an OpenCV-only pipeline on the same rendered videos
# (built-in arena and the e-Yantra artwork; 1080p, ~65° FOV, distortion, noise, slight blur,
# H.264): position mean/max error (cm), heading error (deg), frames/s. Then throughput and peak
# memory of `tagtrail localize` on a 60 s 1080p video against a 4 s one.
#   bash bench/localize.sh [--quick]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bash "$root/bench/venv.sh"
out="$root/bench/out/localize"
mkdir -p "$out"
cargo build --release -p tagtrail --manifest-path "$root/Cargo.toml"
bin="$root/target/release/tagtrail"
"$root/bench/.venv/bin/python" "$root/bench/localize.py" "$bin" "$out" "$@"

# Throughput and memory: the built-in tripod video looped to 60 s (same frames, new timestamps).
cargo build --release -p tagtrail-localize --example loop_video --manifest-path "$root/Cargo.toml"
short="$out/builtin_clean_tripod.mp4"
long="$out/builtin_60s.mp4"
[ -f "$long" ] || "$root/target/release/examples/loop_video" "$short" "$long" 60
cam="$out/builtin_camera.yml"
for v in "$short" "$long"; do
  for mode in "" "--fixed-camera"; do
    /usr/bin/time -f "%e s wall, %M KB peak RSS" -o "$out/time.txt" \
      "$bin" localize --arena builtin --camera "$cam" --video "$v" -o "$out/throughput.csv" --quiet $mode 2> "$out/stderr.txt"
    frames=$(wc -l < "$out/throughput.csv")
    secs=$(cut -d' ' -f1 "$out/time.txt")
    echo "$(basename "$v") ${mode:-per-frame}: $frames frames, $(cat "$out/time.txt"), $(python3 -c "print(f'{$frames/$secs:.1f}')") frames/s end to end"
  done
done
# With the ffmpeg decoder (needs scripts/setup.sh --ffmpeg), built apart so the default binary stays.
if cargo build --release -p tagtrail --features ffmpeg --target-dir "$root/target/bench-ffmpeg" --manifest-path "$root/Cargo.toml" 2>/dev/null; then
  ff="$root/target/bench-ffmpeg/release/tagtrail"
  for threads in 1 2; do
    /usr/bin/time -f "%e s wall, %M KB peak RSS" -o "$out/time.txt" \
      "$ff" localize --arena builtin --camera "$cam" --video "$long" --decoder ffmpeg --ffmpeg-threads $threads -o "$out/throughput.csv" --quiet 2> "$out/stderr.txt"
    frames=$(wc -l < "$out/throughput.csv")
    secs=$(cut -d' ' -f1 "$out/time.txt")
    echo "$(basename "$long") ffmpeg decoder, $threads thread(s): $frames frames, $(cat "$out/time.txt"), $(python3 -c "print(f'{$frames/$secs:.1f}')") frames/s end to end"
  done
fi

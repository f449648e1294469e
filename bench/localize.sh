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

# Throughput and memory: the built-in tripod video looped to 60 s (same frames, new timestamps),
# through the library (examples/localize_throughput.rs) with OpenH264 and, when it builds
# (scripts/setup.sh --ffmpeg), FFmpeg; wall time, CPU time and peak RSS from /usr/bin/time.
# On a shared machine the wall figure depends on the load: CPU seconds per frame do not.
cargo build --release -p tagtrail-localize --example loop_video --example localize_throughput --manifest-path "$root/Cargo.toml"
short="$out/builtin_clean_tripod.mp4"
long="$out/builtin_60s.mp4"
[ -f "$long" ] || "$root/target/release/examples/loop_video" "$short" "$long" 60
cam="$out/builtin_camera.yml"
measure() {  # label binary args...
  local label="$1"; shift
  /usr/bin/time -f "%e %U %S %M" -o "$out/time.txt" "$@" > "$out/run.txt"
  read -r wall user sys rss < "$out/time.txt"
  echo "$label: $(cat "$out/run.txt"); CPU $(python3 -c "print(f'{($user+$sys):.1f}')") s, peak RSS $((rss / 1024)) MB, load $(cut -d' ' -f1 /proc/loadavg)"
}
ex="$root/target/release/examples/localize_throughput"
for v in "$short" "$long"; do
  measure "$(basename "$v") per-frame, OpenH264" "$ex" "$v" "$cam" builtin
  measure "$(basename "$v") --fixed-camera, OpenH264" "$ex" "$v" "$cam" builtin --fixed
done
# Memory over 10 minutes: the 60 s file repeated without re-encoding (needs the ffmpeg CLI), with
# the build without FFmpeg (its shared libraries alone add ~30 MB of RSS). The example prints the
# Rust heap's peak and what is live at the end besides peak RSS.
ten="$out/builtin_600s.mp4"
if [ ! -f "$ten" ] && command -v ffmpeg >/dev/null; then
  ffmpeg -hide_banner -loglevel error -stream_loop 9 -i "$long" -c copy -y "$ten"
fi
if [ -f "$ten" ]; then
  measure "$(basename "$ten") --fixed-camera, OpenH264" "$ex" "$ten" "$cam" builtin --fixed
fi
if cargo build --release -p tagtrail-localize --features ffmpeg --example localize_throughput \
    --target-dir "$root/target/bench-ffmpeg" --manifest-path "$root/Cargo.toml" 2>/dev/null; then
  ff="$root/target/bench-ffmpeg/release/examples/localize_throughput"
  for threads in 1 2; do
    measure "$(basename "$long") per-frame, FFmpeg $threads thread(s)" "$ff" "$long" "$cam" builtin --ffmpeg $threads
    measure "$(basename "$long") --fixed-camera, FFmpeg $threads thread(s)" "$ff" "$long" "$cam" builtin --fixed --ffmpeg $threads
  done
fi

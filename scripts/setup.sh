#!/usr/bin/env bash
# Installs what the default build and tests need beyond the Rust toolchain. Idempotent, and
# quiet when everything is already there.
# Required: a C/C++ compiler and make for openh264's bundled source (Debian: g++, make).
# Optional, always tried: nasm (openh264's assembly kernels, ~20% faster decoding; used when it
# is on PATH the first time openh264 is built); for tests that otherwise skip (saying SKIPPED):
# poppler-utils, with which the PDF tests check our output in a real PDF renderer, chromium, in
# which the report test opens the judge's page headless, and ffmpeg (the CLI), against which the
# video tests compare and with which they make H.264 High-profile and HEVC test clips.
# Opt-in cargo features of tagtrail-video (and of the tagtrail CLI package):
#   --ffmpeg   the `ffmpeg` feature: FFmpeg's -dev libraries, pkg-config and libclang (bindgen)
#   --webcam   the `webcam` feature: libclang (bindgen for the V4L2 headers)
set -euo pipefail
ffmpeg=0
webcam=0
for arg in "$@"; do
  case "$arg" in
    --ffmpeg) ffmpeg=1 ;;
    --webcam) webcam=1 ;;
    *) echo "usage: scripts/setup.sh [--ffmpeg] [--webcam]" >&2; exit 2 ;;
  esac
done

# A Debian package counts as present when dpkg says it is installed.
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

required=()
optional=()
command -v c++ >/dev/null 2>&1 || required+=(g++)
command -v make >/dev/null 2>&1 || required+=(make)
command -v nasm >/dev/null 2>&1 || optional+=(nasm)
command -v pdftoppm >/dev/null 2>&1 || optional+=(poppler-utils)
command -v chromium >/dev/null 2>&1 || optional+=(chromium)
command -v ffmpeg >/dev/null 2>&1 || optional+=(ffmpeg)
feature_packages=()
if [ "$ffmpeg" = 1 ]; then
  feature_packages+=(libavcodec-dev libavformat-dev libavutil-dev pkg-config)
fi
if [ "$ffmpeg" = 1 ] || [ "$webcam" = 1 ]; then
  feature_packages+=(libclang-dev clang)
fi
for p in "${feature_packages[@]}"; do
  installed "$p" || required+=("$p")
done

if [ ${#required[@]} -gt 0 ] || [ ${#optional[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq || echo "setup: apt-get update failed" >&2
  if [ ${#required[@]} -gt 0 ]; then
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${required[@]}" >/dev/null
  fi
  # One at a time, so that one unavailable package does not keep the others out.
  for p in "${optional[@]}"; do
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$p" >/dev/null \
      || echo "setup: could not install $p; the tests that need it will say SKIPPED" >&2
  done
fi

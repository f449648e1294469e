#!/usr/bin/env bash
# Installs what the default build and tests need beyond the Rust toolchain. Idempotent.
# A C/C++ compiler for openh264's bundled source (Debian: g++), and poppler-utils, with which
# the PDF tests check our output in a real PDF renderer (they skip, saying so, without it),
# and chromium, in which the evaluation report test opens the judge's page headless.
# Optional features name their own packages in docs/video.md.
set -euo pipefail
need=()
command -v c++ >/dev/null 2>&1 || need+=(g++)
command -v make >/dev/null 2>&1 || need+=(make)
command -v pdftoppm >/dev/null 2>&1 || need+=(poppler-utils)
command -v chromium >/dev/null 2>&1 || need+=(chromium)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi

#!/usr/bin/env bash
# Installs what the default build and tests need beyond the Rust toolchain. Idempotent.
# Required: a C/C++ compiler and make for openh264's bundled source (Debian: g++, make).
# For tests that otherwise skip (saying SKIPPED): poppler-utils, with which the PDF tests check
# our output in a real PDF renderer, and chromium, in which the report test opens the judge's
# page headless. Optional features name their own packages in docs/video.md.
set -euo pipefail
required=()
optional=()
command -v c++ >/dev/null 2>&1 || required+=(g++)
command -v make >/dev/null 2>&1 || required+=(make)
command -v pdftoppm >/dev/null 2>&1 || optional+=(poppler-utils)
command -v chromium >/dev/null 2>&1 || optional+=(chromium)
if [ ${#required[@]} -gt 0 ] || [ ${#optional[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq || echo "setup: apt-get update failed" >&2
  if [ ${#required[@]} -gt 0 ]; then
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${required[@]}" >/dev/null
  fi
  if [ ${#optional[@]} -gt 0 ]; then
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${optional[@]}" >/dev/null \
      || echo "setup: could not install ${optional[*]}; the tests that need them will say SKIPPED" >&2
  fi
fi

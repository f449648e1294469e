#!/usr/bin/env bash
# Creates bench/.venv with the peers we measure against (OpenCV; locus-tag when available).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if [ ! -x "$here/.venv/bin/python" ]; then
  python3 -m venv "$here/.venv"
  "$here/.venv/bin/pip" install --quiet opencv-contrib-python-headless numpy
  "$here/.venv/bin/pip" install --quiet locus-tag || echo "bench: locus-tag not installable here; it is left out" >&2
fi

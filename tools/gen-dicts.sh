#!/usr/bin/env bash
# Regenerates the dictionary tables and the OpenCV fixture. Needs python3 and PyPI access.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet opencv-contrib-python-headless numpy
fi
"$venv/bin/python" "$here/opencv_dicts.py"

#!/usr/bin/env bash
# Setup step of the warp benchmark: installs the peer tools peers.py runs.
# Never part of the tests. Needs root (apt) and the PyPI registry.
set -euo pipefail
if ! [ -x /usr/bin/convert ] && ! command -v magick >/dev/null; then
  apt-get update -qq && apt-get install -y -qq imagemagick >/dev/null
fi
python3 -m pip install -q numpy scipy opencv-python-headless libigl

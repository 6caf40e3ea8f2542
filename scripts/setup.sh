#!/usr/bin/env bash
# Set up a fresh Debian machine for taichi-sph: the system packages, then a virtual
# environment .venv/ holding the package (editable) with its test and video extras.
# Safe to run again. A venv because Debian's own python3 refuses system-wide pip installs.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

# Python with venv; Mesa's software Vulkan (lavapipe) so GGUI renders off-screen on a
# CPU-only machine; Xvfb (with xauth, which xvfb-run uses) for the live sandbox's test on a
# machine without a screen. (Videos use imageio-ffmpeg's own ffmpeg: no system ffmpeg.)
if command -v apt-get >/dev/null 2>&1; then
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
        python3 python3-pip python3-venv mesa-vulkan-drivers libvulkan1 xvfb xauth >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[test,video]"
.venv/bin/python -c "import taichi_sph, taichi; print('taichi-sph', taichi_sph.__version__, 'ready in .venv')" 2>&1 | tail -1

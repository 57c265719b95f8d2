#!/usr/bin/env bash
# Makes sure MuJoCo can render snapshots offscreen on the CPU: EGL through Mesa's software
# driver. Installs Debian's packages only when the libraries are missing (needs root).
set -euo pipefail
if ldconfig -p | grep -q 'libEGL.so.1' && ldconfig -p | grep -q 'libEGL_mesa.so.0'; then
    exit 0
fi
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
    echo "offscreen rendering needs libEGL and Mesa (Debian: libegl1 libegl-mesa0" \
         "libgl1-mesa-dri); install them as root" >&2
    exit 1
fi
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri

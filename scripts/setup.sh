#!/usr/bin/env bash
# Installs every system package reel needs on Debian (run as root). Idempotent and quick when
# everything is already there.
set -euo pipefail
PKGS=(build-essential pkg-config libopencv-dev libclang-dev clang graphviz procps
  # the font `reel trials` labels its PNG plots with
  fonts-dejavu-core
  # ROS 1 for the dVRK backend's tests (a real roscore, the rospy fake PSM, genpy for the
  # crtk_msgs Python the tests generate); the backend itself builds without them.
  ros-core python3-rospy python3-genpy ros-std-msgs ros-geometry-msgs ros-sensor-msgs
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found; install the Rust toolchain (rustup) first" >&2; exit 1; }

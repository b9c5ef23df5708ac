#!/usr/bin/env bash
# Installs, only when missing, the Debian packages gvio needs. Idempotent and quiet when all
# is present; runs `apt-get update` once, and only when something has to be installed.
# LibTorch (libtorch-dev) is for gvio/learned (SEA-RAFT); GVIO_WITH_TORCH=0 skips it.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libopencv-dev libceres-dev libyaml-cpp-dev libcli11-dev
  nlohmann-json3-dev libspdlog-dev libfmt-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # ROS 1 bags (VIODE): gvio/io/rosbag_io.cpp; without them the bag reader is not built.
  librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev
)
if [ "${GVIO_WITH_TORCH:-1}" = "1" ]; then
  packages+=(libtorch-dev)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"

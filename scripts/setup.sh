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
  # ROS 1 bags (VIODE): gvio/io/rosbag_read.cpp and friends; without them the bag reader is not built.
  librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev
)
# `gvio bench --executor slurm` and its test (a one-node cluster on localhost, tests/slurm):
# Slurm's command-line tools and daemons and munge. GVIO_WITH_SLURM=0 skips them (the test is
# then skipped, saying so).
# `make fuzz` (scripts/fuzz.sh): clang and its libFuzzer/sanitizer runtimes; only when asked.
if [ "${GVIO_WITH_FUZZ:-0}" = "1" ]; then
  packages+=(clang libclang-rt-14-dev)
fi
if [ "${GVIO_WITH_SLURM:-1}" = "1" ]; then
  packages+=(slurm-wlm munge)
fi
# `gvio ros` (gvio/ros, docs/ros.md) and its test ros.integration (rosmaster, rosbag play and
# record, roslaunch, rospy): Debian's ROS 1. GVIO_WITH_ROS=0 skips them (the node is then not
# built and the test is skipped, saying so).
if [ "${GVIO_WITH_ROS:-1}" = "1" ]; then
  packages+=(libroscpp-dev libtf2-ros-dev libdiagnostic-msgs-dev libgeometry-msgs-dev
             python3-rosmaster python3-rosbag python3-rostopic python3-roslaunch python3-rospy
             python3-nav-msgs python3-sensor-msgs python3-diagnostic-msgs)
fi
if [ "${GVIO_WITH_TORCH:-1}" = "1" ]; then
  packages+=(libtorch-dev)
fi
# report.html (gvio/report): the page's libraries come from npm (web/package-lock.json) and its
# test runs in Debian's Chromium. GVIO_WITH_WEB=0 skips both (runs then warn that no
# report.html is written, and the browser test is skipped).
if [ "${GVIO_WITH_WEB:-1}" = "1" ]; then
  packages+=(nodejs chromium)
  command -v npm >/dev/null 2>&1 || packages+=(npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    # node/npm may come from elsewhere (NodeSource's nodejs bundles npm): a working command
    # counts as installed.
    if [ "$p" = nodejs ] && command -v node >/dev/null 2>&1; then continue; fi
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "setup: done"
fi

# The report's npm packages, exactly as web/package-lock.json pins them (`npm ci`), again only
# when the lock changed since the last install (a stamp in web/node_modules).
if [ "${GVIO_WITH_WEB:-1}" = "1" ]; then
  web="$(cd "$(dirname "$0")/.." && pwd)/web"
  want="$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)"
  stamp="$web/node_modules/.gvio-lock-sha256"
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "setup: npm ci in web/ (report.html libraries, pinned by web/package-lock.json)"
    (cd "$web" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
    echo "$want" > "$stamp"
  fi
fi

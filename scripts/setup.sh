#!/usr/bin/env bash
# Installs the Debian 12 packages arcnav needs, then the replay page's npm packages (web/:
# three.js, esbuild, playwright-core; `npm ci` from web/package-lock.json). Idempotent; run as
# root.
#   scripts/setup.sh          core build, tests, benchmarks, plots, the replay page and its test
#   ARCNAV_WITH_ROS=1 scripts/setup.sh   also ROS 1 for the node
#   ARCNAV_WITH_SLURM=1 scripts/setup.sh also Slurm and munge for make test-slurm
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libnanoflann-dev libembree-dev libyaml-cpp-dev libcli11-dev
  libspdlog-dev libfmt-dev libassimp-dev libpng-dev zlib1g-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-dev
  python3 python3-matplotlib python3-numpy
  chromium fonts-dejavu-core
)
# The replay page is bundled with Node.js; Debian's nodejs and npm unless a Node.js with npm is
# already installed (e.g. from NodeSource, whose nodejs package conflicts with Debian's npm).
if ! command -v npm >/dev/null 2>&1; then
  packages+=(nodejs npm)
fi
if [[ "${ARCNAV_WITH_ROS:-0}" == "1" ]]; then
  # Exactly what ros/arcnav_ros needs (docs/ros.md): roscpp + tf2_ros and the message
  # headers for the node and bridge; catkin (its CMake configs) and genmsg/gencpp with the
  # .msg definitions to generate arcnav_ros/Reference; roscore/roslaunch (python3-roslaunch)
  # and rosbag (record/info) for the integration tests.
  packages+=(catkin python3-catkin-pkg python3-genmsg python3-gencpp
             ros-message-generation ros-message-runtime
             libroscpp-dev libtf2-ros-dev libstd-msgs-dev libgeometry-msgs-dev libsensor-msgs-dev
             libnav-msgs-dev libvisualization-msgs-dev libros-rosgraph-msgs-dev
             ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-visualization-msgs
             ros-rosgraph-msgs python3-roslaunch python3-rosmaster python3-rosgraph
             python3-rosbag)
fi

if [[ "${ARCNAV_WITH_SLURM:-0}" == "1" ]]; then
  # A single-node Slurm for scripts/slurm/test-slurm (scripts/slurm/local-cluster starts the
  # daemons itself, with its own configuration and munge key): the controller, the node
  # daemon, the client commands, munge for their authentication.
  packages+=(slurmctld slurmd slurm-client munge)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

web_packages() {
  # npm ci only when web/node_modules does not hold what web/package-lock.json asks for.
  local here web stamp want
  here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  web="$here/web"
  stamp="$web/node_modules/.arcnav-package-lock.sha256"
  want="$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)"
  if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
    echo "setup: web/node_modules up to date"
    return 0
  fi
  if ! command -v npm >/dev/null 2>&1; then
    echo "setup: warning: npm not found; the replay page will not be built" >&2
    return 0
  fi
  echo "setup: npm ci in web/ (three.js, esbuild, playwright-core)"
  if (cd "$web" && npm ci --no-audit --no-fund --loglevel=error); then
    echo "$want" >"$stamp"
  else
    # The core build and its tests go on; arcnav fly then skips replay.html and says why,
    # and the browser test fails with the reason.
    echo "setup: warning: npm ci in web/ failed; the replay page will not be built" >&2
  fi
}

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
  web_packages
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "setup: missing packages: ${missing[*]}" >&2
  echo "setup: run as root (or: sudo $0)" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
web_packages

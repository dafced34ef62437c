#!/usr/bin/env bash
# Installs the Debian 12 packages arcnav needs. Idempotent; run as root.
#   scripts/setup.sh          core build, tests, benchmarks, plots
#   ARCNAV_WITH_ROS=1 scripts/setup.sh   also ROS 1 for the node
#   ARCNAV_WITH_SLURM=1 scripts/setup.sh also Slurm and munge for make test-slurm
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libnanoflann-dev libembree-dev libyaml-cpp-dev libcli11-dev
  libspdlog-dev libfmt-dev libassimp-dev libpng-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy
)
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

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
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

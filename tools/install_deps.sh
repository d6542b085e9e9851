#!/usr/bin/env bash
# Installs every Debian package surgym needs to build, test and render. Idempotent: packages
# already present are skipped, so every entry point can call it cheaply.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libmujoco-dev libqhull-dev   # physics (MuJoCo's CMake config names qhull's headers)
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev
  libegl-dev libopengl-dev libegl-mesa0 libgl1-mesa-dri   # headless OpenGL through EGL
  libeigen3-dev            # the learners' matrices
  libcli11-dev             # command line parsing
  nlohmann-json3-dev       # JSON output (benchmarks, metrics)
  libtomlplusplus-dev      # sweep configs (TOML)
  libhdf5-dev              # demonstration files (HDF5)
  openmpi-bin              # mpirun for distributed sweeps (surgym reads the rank from its environment)
  libgtest-dev             # tests
  coinor-libipopt-dev      # the OCT QP solver's test oracle (tests/envs/oct), linked by nothing else
  pybind11-dev python3-dev python3-numpy   # the Python module (python/)
  python3-pytest           # the Python API's tests
  clang-format             # style check in CI
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "surgym: missing Debian packages: ${missing[*]}; run this script as root (or install them with apt-get)" >&2
  exit 1
fi
echo "surgym: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null

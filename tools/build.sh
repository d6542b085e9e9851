#!/usr/bin/env bash
# Configures and builds surgym (Release, or the ASan+UBSan preset with --asan). Installs the
# Debian packages first if any is missing. The CLI lands in build/bin/surgym.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/install_deps.sh
preset=release
[ "${1:-}" = "--asan" ] && preset=asan
cmake --preset "$preset" -G Ninja >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"

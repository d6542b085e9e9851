#!/usr/bin/env bash
# Builds surgym and runs its whole test suite (CTest). `--asan` does both under AddressSanitizer
# and UndefinedBehaviorSanitizer (build-asan/). Installs missing Debian packages first.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=release
[ "${1:-}" = "--asan" ] && preset=asan
./tools/build.sh ${1:+"$1"}
ctest --preset "$preset" -j "$(nproc)"

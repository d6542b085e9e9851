#!/bin/sh
# Installs the PyTorch baseline of `surgym bench learner` for Debian's /usr/bin/python3:
#   python3-torch         PyTorch 1.13 (CPU);
#   libopenblas0-pthread  OpenBLAS, which the benchmark loads for torch only (LD_LIBRARY_PATH):
#                         Debian's torch uses the system libblas.so.3, by default the reference
#                         BLAS, whose matrix products are about 10x slower.
# The system BLAS stays what it was: the libblas.so.3 / liblapack.so.3 alternatives are pinned
# to their current choice before OpenBLAS is installed (which would otherwise take them over).
# Idempotent: installs only what is missing. Needs root (apt-get).
set -eu
PYTHON=/usr/bin/python3
OPENBLAS=/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3

need_torch=0
need_openblas=0
"$PYTHON" -c 'import torch' >/dev/null 2>&1 || need_torch=1
[ -e "$OPENBLAS" ] || need_openblas=1
if [ "$need_torch" = 0 ] && [ "$need_openblas" = 0 ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install_torch.sh: the PyTorch baseline is incomplete and installing it needs root: run 'sudo $0'" >&2
  exit 1
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install_torch.sh: apt-get not found: install python3-torch and libopenblas0-pthread (Debian 12) by hand" >&2
  exit 1
fi

packages=""
[ "$need_torch" = 1 ] && packages=" python3-torch"
if [ "$need_openblas" = 1 ]; then
  packages="$packages libopenblas0-pthread"
  for name in libblas.so.3-x86_64-linux-gnu liblapack.so.3-x86_64-linux-gnu; do
    current=$(update-alternatives --query "$name" 2>/dev/null | sed -n 's/^Value: //p')
    if [ -n "$current" ]; then
      update-alternatives --set "$name" "$current" >/dev/null 2>&1 || true
    fi
  done
fi

echo "install_torch.sh: installing$packages with apt-get (a few minutes)" >&2
export DEBIAN_FRONTEND=noninteractive
# shellcheck disable=SC2086  # word splitting of the package list is wanted
if ! { apt-get install -y -q $packages >/dev/null 2>&1 ||
       { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q $packages >/dev/null; }; }; then
  echo "install_torch.sh: apt-get install$packages failed" >&2
  exit 1
fi
if ! "$PYTHON" -c 'import torch' >/dev/null 2>&1; then
  echo "install_torch.sh: python3-torch is installed but '$PYTHON -c \"import torch\"' still fails" >&2
  exit 1
fi
echo "install_torch.sh: ready: PyTorch $("$PYTHON" -c 'import torch; print(torch.__version__)'), OpenBLAS $([ -e "$OPENBLAS" ] && echo yes || echo no)" >&2

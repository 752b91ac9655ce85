#!/usr/bin/env bash
# The GPU path on a machine with an NVIDIA GPU: renders the standard preset at 640x480 on the GPU
# and the CPU, runs HALNet and JORNet training steps at batch 16 on CUDA and the CPU, prints the
# figures (benchmarks/device_check.py). Set up as on any machine (`make setup`), then install a
# CUDA build of the pinned torch over the CPU one, e.g.
#   .venv/bin/pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cu126
# Usage: benchmarks/device_check.sh [device_check.py arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
if command -v nvidia-smi >/dev/null; then
    nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader
else
    echo "nvidia-smi not found: no NVIDIA GPU visible; the GPU figures will be reported absent"
fi
"$PY" -c "import bpy; print('bpy', bpy.app.version_string)"
exec "$PY" benchmarks/device_check.py "$@"

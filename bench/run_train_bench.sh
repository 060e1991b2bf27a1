#!/usr/bin/env bash
# Training samples per second at 192x640, batch 4, ResNet-18, K = 24, 2 threads: devo
# (LibTorch C++) and the same model and losses in PyTorch eager, one after the other on this
# machine. Usage: bench/run_train_bench.sh [steps]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-5}
[ -x build/bench/train_bench ] || scripts/build.sh --bench >/dev/null
build/bench/train_bench --steps "$steps"
/usr/bin/python3 tools/bench_train_pytorch.py --steps "$steps"

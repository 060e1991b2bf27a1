#!/usr/bin/env bash
# Training samples per second at 192x640, global batch 4, ResNet-18, K = 24, on this machine:
#   1. devo (LibTorch C++), one process of 2 threads;
#   2. devo data-parallel, 2 ranks of 1 thread each (2 samples a rank, synchronised BatchNorm,
#      gradients summed over 127.0.0.1), the row to compare with 1;
#   3. the same model and losses in PyTorch eager, 2 threads.
# One after the other, so each has the machine alone. Usage: bench/run_train_bench.sh [steps]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-5}
[ -x build/bench/train_bench ] || scripts/build.sh --bench >/dev/null
build/bench/train_bench --steps "$steps" --threads 2
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
build/bench/train_bench --steps "$steps" --threads 1 --world-size 2 --rank 1 --master-port "$port" &
other=$!
build/bench/train_bench --steps "$steps" --threads 1 --world-size 2 --rank 0 --master-port "$port"
wait "$other"
/usr/bin/python3 tools/bench_train_pytorch.py --steps "$steps"

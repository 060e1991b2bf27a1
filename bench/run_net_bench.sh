#!/usr/bin/env bash
# DevNet inference, devo (LibTorch, bench/net_bench) beside the same architecture in PyTorch
# eager (tools/bench_devnet_pytorch.py), side by side on this machine, same thread count.
# PyTorch runs twice: with glibc malloc (as `python3` starts) and with tcmalloc preloaded
# (the allocator devo links), so the ratio is not an allocator artefact. Both use the
# channels-last layout that devo's inference uses.
#   bench/run_net_bench.sh [threads] [repeat]
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-2} repeat=${2:-10}
[ -x build/bench/net_bench ] || bash scripts/build.sh --bench
tc=$(ls /usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 2>/dev/null || true)
build/bench/net_bench --threads "$threads" --repeat "$repeat" --channels-last 1 --json /tmp/devo_net_bench.json
/usr/bin/python3 tools/bench_devnet_pytorch.py --threads "$threads" --repeat "$repeat" --json /tmp/py_net_bench.json >/dev/null
if [ -n "$tc" ]; then
  LD_PRELOAD=$tc /usr/bin/python3 tools/bench_devnet_pytorch.py --threads "$threads" --repeat "$repeat" \
    --json /tmp/py_net_bench_tc.json >/dev/null
else
  cp /tmp/py_net_bench.json /tmp/py_net_bench_tc.json
fi
/usr/bin/python3 - <<'PY'
import json
d = json.load(open("/tmp/devo_net_bench.json"))
p = json.load(open("/tmp/py_net_bench.json"))
t = json.load(open("/tmp/py_net_bench_tc.json"))
conv = next(r for r in d["runs"] if r["net"] == "conv3x3")
limit = conv["gflop"] / conv["ms"] * 1e3
print(f"\nthreads {d['threads']}; plain 3x3 conv: {limit:.0f} GFLOP/s (the practical limit)")
print(f"{'net':6s} {'resnet':6s} {'size':9s} {'devo ms':>8s} {'GFLOP/s':>8s} {'vs limit':>8s} {'torch ms':>9s} {'torch+tc':>9s} {'ratio':>6s}")
key = lambda r: (r["net"], r["resnet"], r["height"], r["width"])
pm = {key(r): r["ms"] for r in p["runs"]}
tm = {key(r): r["ms"] for r in t["runs"]}
for r in d["runs"]:
    if r["net"] == "conv3x3":
        continue
    k = key(r)
    rate = r["gflop"] / r["ms"] * 1e3
    best_torch = min(pm[k], tm[k])
    print(f"{r['net']:6s} R{r['resnet']:<5d} {r['width']:4d}x{r['height']:<4d} {r['ms']:8.1f} {rate:8.1f} {limit / rate:7.2f}x "
          f"{pm[k]:9.1f} {tm[k]:9.1f} {best_torch / r['ms']:5.2f}x")
print("ratio = the faster PyTorch eager run / devo (> 1: devo is faster)")
PY

#!/usr/bin/env bash
# DevNet inference, devo (LibTorch, bench/net_bench) beside the same architecture in PyTorch
# eager (tools/bench_devnet_pytorch.py), side by side on this machine, same thread count.
# PyTorch runs twice: with glibc malloc (as `python3` starts) and with tcmalloc preloaded
# (the allocator devo links), so the ratio is not an allocator artefact. Both use the
# channels-last layout that devo's inference uses.
# The three run in turn for ROUNDS rounds (default 3) and each figure is the lowest of its
# rounds' medians: on a shared machine other load only ever adds time, and it comes and goes
# by the minute (seen here: one binary's median 109-163 ms a frame within the hour).
#   bench/run_net_bench.sh [threads] [repeat]        (ROUNDS=N in the environment)
set -euo pipefail
cd "$(dirname "$0")/.."
threads=${1:-2} repeat=${2:-10} rounds=${ROUNDS:-3}
[ -x build/bench/net_bench ] || bash scripts/build.sh --bench
tc=$(ls /usr/lib/x86_64-linux-gnu/libtcmalloc_minimal.so.4 2>/dev/null || true)
out=$(mktemp -d)
for r in $(seq 1 "$rounds"); do
  build/bench/net_bench --threads "$threads" --repeat "$repeat" --channels-last 1 \
    --json "$out/devo_$r.json" >/dev/null
  /usr/bin/python3 tools/bench_devnet_pytorch.py --threads "$threads" --repeat "$repeat" \
    --json "$out/torch_$r.json" >/dev/null
  if [ -n "$tc" ]; then
    LD_PRELOAD=$tc /usr/bin/python3 tools/bench_devnet_pytorch.py --threads "$threads" \
      --repeat "$repeat" --json "$out/torchtc_$r.json" >/dev/null
  else
    cp "$out/torch_$r.json" "$out/torchtc_$r.json"
  fi
done
/usr/bin/python3 - "$out" "$rounds" <<'PY'
import json, sys
out, rounds = sys.argv[1], int(sys.argv[2])
key = lambda r: (r["net"], r.get("resnet", 0), r.get("height", 0), r.get("width", 0))
def lowest(name):
    best = {}
    for i in range(1, rounds + 1):
        for r in json.load(open(f"{out}/{name}_{i}.json"))["runs"]:
            k = key(r)
            if k not in best or r["ms"] < best[k]["ms"]:
                best[k] = r
    return best
d, p, t = lowest("devo"), lowest("torch"), lowest("torchtc")
threads = json.load(open(f"{out}/devo_1.json"))["threads"]
conv = next(r for k, r in d.items() if k[0] == "conv3x3")
limit = conv["gflop"] / conv["ms"] * 1e3
print(f"\nthreads {threads}, {rounds} rounds; plain 3x3 conv: {limit:.0f} GFLOP/s (the practical limit)")
print(f"{'net':6s} {'resnet':6s} {'size':9s} {'devo ms':>8s} {'GFLOP':>6s} {'GFLOP/s':>8s} {'vs limit':>8s} "
      f"{'torch ms':>9s} {'torch+tc':>9s} {'ratio':>6s}")
for k, r in d.items():
    if k[0] == "conv3x3":
        continue
    rate = r["gflop"] / r["ms"] * 1e3
    best_torch = min(p[k]["ms"], t[k]["ms"])
    print(f"{r['net']:6s} R{r['resnet']:<5d} {r['width']:4d}x{r['height']:<4d} {r['ms']:8.1f} {r['gflop']:6.1f} "
          f"{rate:8.1f} {limit / rate:7.2f}x {p[k]['ms']:9.1f} {t[k]['ms']:9.1f} {best_torch / r['ms']:5.2f}x")
print("ms: the lowest of the rounds' medians; ratio = the faster PyTorch eager run / devo (> 1: devo is faster)")
PY
rm -rf "$out"

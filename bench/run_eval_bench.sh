#!/usr/bin/env bash
# devo eval against the independent NumPy implementation (tools/traj_eval_numpy.py), side by
# side on the same machine, KITTI 00 ground truth vs ORB-SLAM, sim3 alignment.
#   bench/run_eval_bench.sh            (after scripts/build.sh --bench)
set -euo pipefail
cd "$(dirname "$0")/.."
data=${DEVO_SHARED_DATA:-../shared/data}
gt=$data/kitti_gt_poses/poses/00.txt
est=$data/reference_estimates/evo_KITTI_00/KITTI_00_ORB.txt
[ -x build/bench/eval_bench ] || bash scripts/build.sh --bench

echo "== devo (Google Benchmark, median of 10 repetitions)"
build/bench/eval_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true \
  --benchmark_filter='median|.' --benchmark_format=json >/tmp/devo_eval_bench.json 2>/dev/null
/usr/bin/python3 - "$gt" "$est" <<'PY'
import json, subprocess, sys
d = json.load(open("/tmp/devo_eval_bench.json"))
med = {b["run_name"]: b["real_time"] for b in d["benchmarks"] if b.get("aggregate_name") == "median"}
for k, v in med.items():
    print(f"  {k:45s} {v:9.2f} ms")
np = json.loads(subprocess.check_output(["/usr/bin/python3", "tools/traj_eval_numpy.py", sys.argv[1], sys.argv[2],
                                        "--align", "sim3", "--repeat", "10"]))
np_ms = np["seconds_median"] * 1e3
devo_ms = next(v for k, v in med.items() if k.startswith("BM_EvaluateAllMetrics"))
read_ms = next(v for k, v in med.items() if k.startswith("BM_ReadAndEvaluate"))
print("== NumPy (same metrics: devkit float, ATE, RPE; median of 10, file reading excluded)")
print(f"  {'traj_eval_numpy.py evaluate()':45s} {np_ms:9.2f} ms")
print(f"== ratio NumPy / devo (all metrics, reading excluded): {np_ms / devo_ms:.1f}x")
print(f"   devo reading + all metrics: {read_ms:.1f} ms (target < 50 ms)")
PY

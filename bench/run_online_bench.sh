#!/usr/bin/env bash
# Online adaptation's cost in frame rate: `devo run` with the defaults, without and with
# `--adapt online`, alternated REPS times on the same sequence (so that the machine's drift falls
# on both), and the ratio of the mean frame rates (issue: >= 0.80 on 2 cores). Also says whether
# each mode gave the same trajectory bytes every time (the runs are deterministic).
#   bench/run_online_bench.sh [SEQUENCE_DIR GT_POSES] [REPS]
# Without a sequence: the 300-frame low-sun look of seed 101 (640x192), made once under
# runs/online_bench/.
set -euo pipefail
cd "$(dirname "$0")/.."
devo=${DEVO:-build/app/devo}  # DEVO=path runs another build (side by side with a baseline)
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
out=runs/online_bench
mkdir -p "$out"
if [ $# -ge 2 ]; then
  seq=$1 gt=$2 reps=${3:-3}
else
  seq=$out/low_sun_300/sequences/00 gt=$out/low_sun_300/poses/00.txt reps=${1:-3}
  [ -f "$seq/times.txt" ] ||
    "$devo" synth --out "$out/low_sun_300" --frames 300 --seed 101 --preset small \
      --look low-sun > "$out/synth.log" 2>&1
fi
for rep in $(seq 1 "$reps"); do
  for mode in off online; do
    run=$out/${mode}_$rep
    rm -rf "$run"
    extra=()
    [ "$mode" = online ] && extra=(--adapt online)
    "$devo" run --sequence "$seq" --gt "$gt" --out "$run" "${extra[@]}" > "$run.log" 2>&1 ||
      { cat "$run.log"; exit 1; }
  done
done
/usr/bin/python3 - "$out" "$reps" <<'EOF'
import json, statistics, sys
out, reps = sys.argv[1], int(sys.argv[2])
fps, same = {}, {}
for mode in ("off", "online"):
    runs = [f"{out}/{mode}_{r}" for r in range(1, reps + 1)]
    fps[mode] = [json.load(open(f"{r}/summary.json"))["fps"] for r in runs]
    trajectories = {open(f"{r}/trajectory.txt").read() for r in runs}
    same[mode] = len(trajectories) == 1
    ate = json.load(open(f"{runs[0]}/eval.json"))["ate"]["rmse_m"]
    adapt = json.load(open(f"{runs[0]}/summary.json")).get("adapt", {})
    extra = (f"  updates {adapt['updates']} swaps {adapt['swaps']} tracker waited "
             f"{adapt['wait_seconds']:.2f} s" if adapt else "")
    print(f"{mode:6s} frames/s {' '.join(f'{v:6.2f}' for v in fps[mode])}  ATE sim3 {ate:.3f} m"
          f"  same bytes every run: {'yes' if same[mode] else 'NO'}{extra}")
ratio = statistics.mean(fps["online"]) / statistics.mean(fps["off"])
print(f"online / off, by the mean frame rates: {ratio:.3f}")
EOF

#!/usr/bin/env bash
# How far one sequence's ATE moves under perturbations that change nothing a user would call
# a setting: the default run, then runs with refine.huber scaled by 1 +- k 1e-5 (k = 1..N/2).
# On a short real excerpt the backend's discrete choices (which points the epipolar search
# takes, which pairs the occlusion test keeps) cascade from round-off, so one run is one draw;
# DSO's figures are reported over several runs for the same reason. Prints each run's ATE
# (sim3) and the median, minimum and maximum.
#   bench/run_spread.sh SEQUENCE_DIR GT_POSES [N=6] [MODEL]
# e.g. bench/run_spread.sh ../shared/data/kitti_odometry_06_excerpt/sequences/06 \
#        ../shared/data/kitti_odometry_06_excerpt/poses/06.txt
# Runs go to runs/spread/ (mapping off: it does not touch the trajectory).
set -euo pipefail
cd "$(dirname "$0")/.."
seq=${1:?sequence folder}
gt=${2:?ground-truth poses}
n=${3:-6}
model=${4:-models/devnet_r18_k24_96x320}
devo=${DEVO:-build/app/devo}
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
out=runs/spread
mkdir -p "$out"
ates=()
for ((k = 0; k <= n; ++k)); do
  # k = 0: the default 9; odd k: 9 (1 + ceil(k / 2) 1e-5), even k: 9 (1 - k / 2 1e-5).
  huber=$(awk -v k=$k 'BEGIN{printf "%.8f", 9 * (1 + (k % 2 ? 1 : -1) * int((k + 1) / 2) * 1e-5)}')
  printf 'refine:\n  huber: %s\nmap:\n  enabled: false\n' "$huber" > "$out/run_$k.yaml"
  rm -rf "$out/run_$k"
  "$devo" run --sequence "$seq" --gt "$gt" --model "$model" --config "$out/run_$k.yaml" \
    --out "$out/run_$k" > "$out/run_$k.log" 2>&1 || { cat "$out/run_$k.log"; exit 1; }
  ate=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['ate']['rmse_m'])" \
    "$out/run_$k/eval.json")
  printf 'refine.huber %s: ATE sim3 %.3f m\n' "$huber" "$ate"
  ates+=("$ate")
done
/usr/bin/python3 - "${ates[@]}" <<'EOF'
import statistics, sys
v = [float(a) for a in sys.argv[1:]]
print(f"{len(v)} runs: median {statistics.median(v):.3f} m, min {min(v):.3f}, max {max(v):.3f}")
EOF

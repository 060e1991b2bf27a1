#!/usr/bin/env bash
# The camera-height scale over the perturbed runs of bench/run_spread.sh (refine.huber scaled
# by 1 +- k 1e-5: one run is one draw on a short real excerpt): each run with --camera-height,
# mapping off, scored by `devo eval --align se3` (no scale from the ground truth) and
# `--align sim3`. Prints per run the two ATEs, their ratio, the sim3 scale - 1 and the spread
# of the keyframes' height ratios (interquartile range over the median), then the medians.
#   bench/run_camera_height_spread.sh SEQUENCE_DIR GT_POSES [N=6] [MODEL] [HEIGHT=1.65] [EXTRA_YAML]
# EXTRA_YAML: more config lines for every run, e.g. $'camera_height:\n  road_alignment: false'.
# e.g. bench/run_camera_height_spread.sh ../shared/data/kitti_odometry_06_excerpt/sequences/06 \
#        ../shared/data/kitti_odometry_06_excerpt/poses/06.txt
# Runs go to ${OUT:-runs/camera_height_spread}/.
set -euo pipefail
cd "$(dirname "$0")/.."
seq=${1:?sequence folder}
gt=${2:?ground-truth poses}
n=${3:-6}
model=${4:-models/devnet_r18_k24_96x320}
height=${5:-1.65}
extra=${6:-}
devo=${DEVO:-build/app/devo}
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
out=${OUT:-runs/camera_height_spread}
mkdir -p "$out"
for ((k = 0; k <= n; ++k)); do
  huber=$(awk -v k=$k 'BEGIN{printf "%.8f", 9 * (1 + (k % 2 ? 1 : -1) * int((k + 1) / 2) * 1e-5)}')
  printf 'refine:\n  huber: %s\nmap:\n  enabled: false\n%s\n' "$huber" "$extra" > "$out/run_$k.yaml"
  rm -rf "$out/run_$k"
  "$devo" run --sequence "$seq" --gt "$gt" --model "$model" --config "$out/run_$k.yaml" \
    --camera-height "$height" --out "$out/run_$k" > "$out/run_$k.log" 2>&1 ||
    { cat "$out/run_$k.log"; exit 1; }
  for a in se3 sim3; do
    "$devo" eval --gt "$gt" --est "$out/run_$k/trajectory.txt" --align $a \
      --json "$out/run_${k}_$a.json" -q > /dev/null
  done
done
/usr/bin/python3 - "$out" "$n" <<'EOF'
import json, statistics, sys
out, n = sys.argv[1], int(sys.argv[2])
rows = []
for k in range(n + 1):
    se3 = json.load(open(f"{out}/run_{k}_se3.json"))["ate"]["rmse_m"]
    s3 = json.load(open(f"{out}/run_{k}_sim3.json"))
    sim3, scale = s3["ate"]["rmse_m"], s3["alignment"]["scale"] - 1
    ch = json.load(open(f"{out}/run_{k}/summary.json"))["camera_height"]
    r = sorted(h["ratio"] for h in ch["keyframes_detail"] if h["found"])
    q = statistics.quantiles(r, n=4) if len(r) >= 2 else [0, r[0] if r else 0, 0]
    iqr = (q[2] - q[0]) / q[1] if q[1] else 0
    rows.append((se3, sim3, se3 / sim3, scale, iqr, ch["keyframes_aligned"], ch["keyframes"]))
    print(f"run {k}: se3 {se3:.3f} m, sim3 {sim3:.3f} m, se3/sim3 {se3 / sim3:.2f}, "
          f"scale {100 * scale:+.1f} %, keyframe ratios IQR {100 * iqr:.1f} % of the median, "
          f"{ch['keyframes_aligned']}/{ch['keyframes']} aligned")
med = lambda i: statistics.median(r[i] for r in rows)
print(f"{n + 1} runs: median se3 {med(0):.3f} m, sim3 {med(1):.3f} m, se3/sim3 {med(2):.2f} "
      f"({min(r[2] for r in rows):.2f}..{max(r[2] for r in rows):.2f}), "
      f"|scale - 1| max {100 * max(abs(r[3]) for r in rows):.1f} %, IQR median {100 * med(4):.1f} %")
EOF

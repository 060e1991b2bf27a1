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
# Environment:
#   CAMERA_HEIGHT=H  every run with --camera-height H (1.65 for KITTI, auto for devo synth),
#                    scored by `devo eval --align se3` (no scale from the ground truth) and
#                    `--align sim3`: per run the two ATEs, their ratio, the sim3 scale - 1 and
#                    the spread of the keyframes' height ratios (IQR over the median)
#   EXTRA=LINES      more config lines for every run, e.g. $'camera_height:\n  window: 11'
#   REFINE=LINES     more keys of the refine: block (which the perturbation already opens, so
#                    EXTRA cannot hold one), indented, e.g. $'  cell_px: 16\n  marginalize: false'
#   OUT=DIR          where the runs go (runs/spread)
# Mapping is off: it does not touch the trajectory.
set -euo pipefail
cd "$(dirname "$0")/.."
seq=${1:?sequence folder}
gt=${2:?ground-truth poses}
n=${3:-6}
model=${4:-models/devnet_r18_k24_96x320}
devo=${DEVO:-build/app/devo}
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
out=${OUT:-runs/spread}
height=${CAMERA_HEIGHT:-}
mkdir -p "$out"
for ((k = 0; k <= n; ++k)); do
  # k = 0: the default 9; odd k: 9 (1 + ceil(k / 2) 1e-5), even k: 9 (1 - k / 2 1e-5).
  huber=$(awk -v k=$k 'BEGIN{printf "%.8f", 9 * (1 + (k % 2 ? 1 : -1) * int((k + 1) / 2) * 1e-5)}')
  printf 'refine:\n  huber: %s\n%s\nmap:\n  enabled: false\n%s\n' "$huber" "${REFINE:-}" "${EXTRA:-}" \
    > "$out/run_$k.yaml"
  rm -rf "$out/run_$k"
  "$devo" run --sequence "$seq" --gt "$gt" --model "$model" --config "$out/run_$k.yaml" \
    ${height:+--camera-height "$height"} --out "$out/run_$k" > "$out/run_$k.log" 2>&1 ||
    { cat "$out/run_$k.log"; exit 1; }
  # The run's own eval.json is the sim3 one; the se3 one is scored here.
  [ -z "$height" ] || "$devo" eval --gt "$gt" --est "$out/run_$k/trajectory.txt" --align se3 \
    --json "$out/run_${k}_se3.json" -q > /dev/null
done
/usr/bin/python3 - "$out" "$n" "$height" <<'EOF'
import json, statistics, sys
out, n, height = sys.argv[1], int(sys.argv[2]), sys.argv[3]
if not height:
    v = []
    for k in range(n + 1):
        v.append(json.load(open(f"{out}/run_{k}/eval.json"))["ate"]["rmse_m"])
        print(f"run {k}: ATE sim3 {v[-1]:.3f} m")
    print(f"{len(v)} runs: median {statistics.median(v):.3f} m, min {min(v):.3f}, max {max(v):.3f}")
    sys.exit(0)
rows = []
for k in range(n + 1):
    se3 = json.load(open(f"{out}/run_{k}_se3.json"))["ate"]["rmse_m"]
    s3 = json.load(open(f"{out}/run_{k}/eval.json"))
    sim3, scale = s3["ate"]["rmse_m"], s3["alignment"]["scale"] - 1
    ch = json.load(open(f"{out}/run_{k}/summary.json"))["camera_height"]
    r = sorted(h["ratio"] for h in ch["keyframes_detail"] if h["found"])
    q = statistics.quantiles(r, n=4) if len(r) >= 2 else [0, r[0] if r else 0, 0]
    iqr = (q[2] - q[0]) / q[1] if q[1] else 0
    rows.append((se3, sim3, se3 / sim3, scale, iqr))
    print(f"run {k}: se3 {se3:.3f} m, sim3 {sim3:.3f} m, se3/sim3 {se3 / sim3:.2f}, "
          f"scale {100 * scale:+.1f} %, keyframe ratios IQR {100 * iqr:.1f} % of the median, "
          f"{ch['keyframes_aligned']}/{ch['keyframes']} aligned")
med = lambda i: statistics.median(r[i] for r in rows)
print(f"{n + 1} runs: median se3 {med(0):.3f} m, sim3 {med(1):.3f} m, se3/sim3 {med(2):.2f} "
      f"({min(r[2] for r in rows):.2f}..{max(r[2] for r in rows):.2f}), "
      f"|scale - 1| max {100 * max(abs(r[3]) for r in rows):.1f} %, IQR median {100 * med(4):.1f} %")
EOF

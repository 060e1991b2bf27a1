#!/usr/bin/env bash
# The DevNet ablation on synthetic data (paper table style): baseline, without M_o, without
# L_d, without the brightness transform, K = 8 / 16 / 24. Every row is trained from scratch
# with its config in configs/ablation/ (same data, seed, resolution and number of steps; one
# change per row) and evaluated with `devo eval-depth` (Eigen protocol, median scaling) on
# held-out synthetic sequences whose seeds no row trained on.
#
# Usage: scripts/ablation.sh [OUT_DIR] [STEPS]
#   OUT_DIR  default runs/ablation (training folders, eval JSON, table.md)
#   STEPS    overrides optim.max_steps of every row (default: the configs' 300)
# A row whose eval JSON exists is skipped, so an interrupted ablation continues; a row whose
# training stopped half way resumes from its last checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/ablation}
steps=${2:-}
devo=build/app/devo
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
mkdir -p "$out"

# Training data: seeds 11-16 (the demo model's), held-out: seeds 101-102.
train_data=$out/data/train
heldout=$out/data/heldout
for s in 11 12 13 14 15 16; do
  [ -f "$train_data/sequences/$s/times.txt" ] ||
    "$devo" synth --out "$train_data" --frames 300 --seed "$s" --sequence "$s" --width 320 --height 96
done
for s in 101 102; do
  [ -f "$heldout/sequences/$s/times.txt" ] ||
    "$devo" synth --out "$heldout" --frames 100 --seed "$s" --sequence "$s" --width 320 --height 96
done

rows=(baseline no_occlusion_mask no_depth_consistency no_brightness k08 k16)
for row in "${rows[@]}"; do
  [ -f "$out/$row.json" ] && continue
  args=(--data "$train_data" --split odometry --out "$out/$row" --config "configs/ablation/$row.yaml")
  [ -n "$steps" ] && args+=(--steps "$steps")
  [ -f "$out/$row/checkpoints/latest" ] && args+=(--resume)
  echo "== $row"
  "$devo" train "${args[@]}" > "$out/$row.train.log" 2>&1
  "$devo" eval-depth --model "$out/$row/model" --data "$heldout" --json "$out/$row.json.tmp" \
    > "$out/$row.eval.txt"
  mv "$out/$row.json.tmp" "$out/$row.json"
done
[ -f "$out/constant.json" ] ||
  { "$devo" eval-depth --model "$out/baseline/model" --data "$heldout" --constant-baseline \
      --json "$out/constant.json.tmp" > /dev/null && mv "$out/constant.json.tmp" "$out/constant.json"; }

/usr/bin/python3 - "$out" "${rows[@]}" <<'EOF'
import json, sys
out, rows = sys.argv[1], sys.argv[2:]
names = {"baseline": "baseline (all terms, K = 24)", "no_occlusion_mask": "without M_o",
         "no_depth_consistency": "without L_d", "no_brightness": "without a I + b, L_r",
         "k08": "K = 8", "k16": "K = 16", "constant": "constant depth (median-scaled)"}
keys = ["abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3"]
lines = ["| row | steps | " + " | ".join(keys) + " |", "|" + "---|" * (len(keys) + 2)]
for row in rows + ["constant"]:
    m = json.load(open(f"{out}/{row}.json"))
    steps = "-"
    if row != "constant":
        summary = json.load(open(f"{out}/{row}/summary.json"))
        steps = str(summary.get("steps", "?"))
    lines.append(f"| {names[row]} | {steps} | " + " | ".join(f"{m[k]:.3f}" for k in keys) + " |")
table = "\n".join(lines) + "\n"
open(f"{out}/table.md", "w").write(table)
print(table, end="")
EOF

#!/usr/bin/env bash
# The README's odometry table: `devo run` with the demo model on the synthetic sequences
# (seeds 101 and 102, 80 frames, `devo demo`'s; held-out 302 and 303, 600 frames) and on the
# real KITTI 06 excerpt of ../shared/data when present, ATE (sim3) and RPE(1) of the raw
# pose-network chain and of the refined trajectory, and frames per second, all with the one
# default configuration (configs/default.yaml). Rows with --camera-height add the ATE under
# se3 alignment (no scale from the ground truth) and the sim3 alignment's scale - 1.
#   bench/run_odometry_table.sh [EXTRA_YAML]   (keys added to every run's config)
#   MODEL=DIR bench/run_odometry_table.sh        (another model folder than the bundled one)
# Sequences are made once under runs/seqs/; runs go to runs/odometry_table/.
set -euo pipefail
cd "$(dirname "$0")/.."
extra=${1:-}
devo=${DEVO:-build/app/devo}  # DEVO=path runs another build (side by side with a baseline)
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
model=${MODEL:-models/devnet_r18_k24_96x320}   # MODEL=DIR: another model folder
mkdir -p runs/seqs runs/odometry_table
for s in 101 102; do
  [ -f runs/seqs/s$s/poses/00.txt ] ||
    "$devo" synth --out runs/seqs/s$s --frames 80 --seed $s --preset small > /dev/null
done
for s in 302 303; do
  [ -f runs/seqs/s$s/poses/00.txt ] ||
    "$devo" synth --out runs/seqs/s$s --frames 600 --seed $s --preset small --supersample 1 > /dev/null
done
row() {  # name sequence_dir gt base_config [extra devo run arguments]
  local name=$1 seq=$2 gt=$3 base=$4
  shift 4
  local out=runs/odometry_table/${name//[^a-zA-Z0-9]/_}
  { [ -n "$base" ] && cat "$base"; [ -n "$extra" ] && cat "$extra"; true; } > "$out.yaml"
  rm -rf "$out"
  "$devo" run --sequence "$seq" --gt "$gt" --model "$model" --config "$out.yaml" --out "$out" \
    "$@" > "$out.log" 2>&1 || { tail -5 "$out.log"; return 1; }
  local se3=""
  if [ $# -gt 0 ]; then
    "$devo" eval --gt "$gt" --est "$out/trajectory.txt" --align se3 --json "$out/eval_se3.json" -q
    se3="$out/eval_se3.json"
  fi
  /usr/bin/python3 - "$out/summary.json" "$name" "$se3" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); e = s["eval"]; t = s.get("tracking", {})
line = (f"{sys.argv[2]:<28s} {s['frames']:5d} {s['fps']:6.2f} {e['ate_rmse_m']['raw']:9.3f} "
        f"{e['ate_rmse_m']['refined']:9.3f} {e['rpe_trans_rmse_m']['raw']:7.3f} / "
        f"{e['rpe_trans_rmse_m']['refined']:.3f} {e['rpe_rot_rmse_deg']['raw']:7.3f} / "
        f"{e['rpe_rot_rmse_deg']['refined']:.3f} {s['keyframes']:5d} {t.get('failed', 0):5d}")
if sys.argv[3]:
    sim3 = json.load(open(sys.argv[1].replace("summary.json", "eval.json")))
    se3 = json.load(open(sys.argv[3]))
    scale = sim3["alignment"].get("scale", 1.0)
    line += (f"   se3 ATE {se3['ate']['rmse_m']:.3f} m ({se3['ate']['rmse_m'] / e['ate_rmse_m']['refined']:.2f}x"
             f" sim3), scale error (sim3 scale - 1) {100 * (scale - 1):+.1f} %")
print(line)
PY
}
printf '%-28s %5s %6s %9s %9s %15s %15s %5s %5s\n' sequence frames fps "ATE raw" "ATE ref" \
  "RPE t raw/ref" "RPE r raw/ref" kf fail
nomap=runs/odometry_table/nomap.yaml
printf 'map:\n  enabled: false\n' > "$nomap"
row "synthetic 101 (demo, map)" runs/seqs/s101/sequences/00 runs/seqs/s101/poses/00.txt ""
row "synthetic 102" runs/seqs/s102/sequences/00 runs/seqs/s102/poses/00.txt ""
row "synthetic 302" runs/seqs/s302/sequences/00 runs/seqs/s302/poses/00.txt "$nomap"
row "synthetic 303" runs/seqs/s303/sequences/00 runs/seqs/s303/poses/00.txt "$nomap"
row "synthetic 302, camera height" runs/seqs/s302/sequences/00 runs/seqs/s302/poses/00.txt \
  "$nomap" --camera-height 1.65
row "synthetic 303, camera height" runs/seqs/s303/sequences/00 runs/seqs/s303/poses/00.txt \
  "$nomap" --camera-height 1.65
k=../shared/data/kitti_odometry_06_excerpt
if [ -d "$k/sequences/06" ]; then
  row "KITTI 06 excerpt" "$k/sequences/06" "$k/poses/06.txt" ""
  row "KITTI 06 excerpt, camera height" "$k/sequences/06" "$k/poses/06.txt" "" --camera-height 1.65
  # The classical peer (OpenCV KLT + 5-point essential matrix, unit steps) on the same frames.
  peer=../shared/tools/peer_klt_vo.py
  if [ -f "$peer" ] && /usr/bin/python3 "$peer" "$k/sequences/06" runs/odometry_table/klt_06.txt \
      > runs/odometry_table/klt_06.log 2>&1; then
    "$devo" eval --gt "$k/poses/06.txt" --est runs/odometry_table/klt_06.txt --align sim3 |
      sed -n 's/^ *ATE  \[m\] *rmse \([0-9.]*\).*/KITTI 06 excerpt, KLT peer: ATE (sim3) \1 m/p'
  fi
else
  echo "KITTI 06 excerpt: ../shared/data/kitti_odometry_06_excerpt absent, rows skipped"
fi

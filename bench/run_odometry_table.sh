#!/usr/bin/env bash
# The README's odometry table: `devo run` with the demo model on the synthetic sequences
# (seeds 101 and 102, 80 frames, `devo demo`'s; held-out 302 and 303, 600 frames) and on the
# real KITTI 06 excerpt of ../shared/data when present, ATE (sim3) and RPE(1) of the raw
# pose-network chain and of the refined trajectory, and frames per second.
#   bench/run_odometry_table.sh [EXTRA_YAML]   (keys added to every run's config)
# Sequences are made once under runs/seqs/; runs go to runs/odometry_table/.
set -euo pipefail
cd "$(dirname "$0")/.."
extra=${1:-}
devo=build/app/devo
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
model=models/devnet_r18_k24_96x320
mkdir -p runs/seqs runs/odometry_table
for s in 101 102; do
  [ -f runs/seqs/s$s/poses/00.txt ] ||
    "$devo" synth --out runs/seqs/s$s --frames 80 --seed $s --preset small > /dev/null
done
for s in 302 303; do
  [ -f runs/seqs/s$s/poses/00.txt ] ||
    "$devo" synth --out runs/seqs/s$s --frames 600 --seed $s --preset small --supersample 1 > /dev/null
done
row() {  # name sequence_dir gt base_config
  local name=$1 seq=$2 gt=$3 base=$4
  local out=runs/odometry_table/${name//[^a-zA-Z0-9]/_}
  { [ -n "$base" ] && cat "$base"; [ -n "$extra" ] && cat "$extra"; true; } > "$out.yaml"
  rm -rf "$out"
  "$devo" run --sequence "$seq" --gt "$gt" --model "$model" --config "$out.yaml" --out "$out" \
    > "$out.log" 2>&1 || { tail -5 "$out.log"; return 1; }
  /usr/bin/python3 - "$out/summary.json" "$name" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); e = s["eval"]; t = s.get("tracking", {})
print(f"{sys.argv[2]:<28s} {s['frames']:5d} {s['fps']:6.2f} {e['ate_rmse_m']['raw']:9.3f} "
      f"{e['ate_rmse_m']['refined']:9.3f} {e['rpe_trans_rmse_m']['raw']:7.3f} / "
      f"{e['rpe_trans_rmse_m']['refined']:.3f} {e['rpe_rot_rmse_deg']['raw']:7.3f} / "
      f"{e['rpe_rot_rmse_deg']['refined']:.3f} {s['keyframes']:5d} {t.get('failed', 0):5d}")
PY
}
printf '%-28s %5s %6s %9s %9s %15s %15s %5s %5s\n' sequence frames fps "ATE raw" "ATE ref" \
  "RPE t raw/ref" "RPE r raw/ref" kf fail
nomap=runs/odometry_table/nomap.yaml
sed 's/^map:$/map:\n  enabled: false/' configs/synthetic.yaml > "$nomap"
row "synthetic 101 (demo, map)" runs/seqs/s101/sequences/00 runs/seqs/s101/poses/00.txt configs/synthetic.yaml
row "synthetic 102" runs/seqs/s102/sequences/00 runs/seqs/s102/poses/00.txt configs/synthetic.yaml
row "synthetic 302" runs/seqs/s302/sequences/00 runs/seqs/s302/poses/00.txt "$nomap"
row "synthetic 303" runs/seqs/s303/sequences/00 runs/seqs/s303/poses/00.txt "$nomap"
k=../shared/data/kitti_odometry_06_excerpt
if [ -d "$k/sequences/06" ]; then
  row "KITTI 06 excerpt, demo yaml" "$k/sequences/06" "$k/poses/06.txt" configs/kitti_demo_model.yaml
  row "KITTI 06 excerpt, no config" "$k/sequences/06" "$k/poses/06.txt" ""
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

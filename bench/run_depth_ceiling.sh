#!/usr/bin/env bash
# What the backend does with depth it can trust, beside what it does with the network's: the
# same `devo run` (default configuration, mapping off) once with the bundled model's depth and
# once with `oracle_depth: true`, on
#   - the bench's 200 synthetic frames (seed 301): the renderer's exact depth;
#   - the KITTI 06 excerpt (when ../shared/data is present): depth from its stereo pairs
#     (tools/stereo_depth.py, OpenCV semi-global matching; devo itself stays monocular).
# The pose network's chain (the relative-pose prior) is the same in both runs. Then, per image
# region, the median ratio of that depth to the network's (every 5th frame), and each
# trajectory's error segment by segment (tools/trajectory_segments.py).
#   bench/run_depth_ceiling.sh
# Outputs go to runs/depth_ceiling/.
set -euo pipefail
cd "$(dirname "$0")/.."
devo=${DEVO:-build/app/devo}
[ -x "$devo" ] || bash scripts/build.sh > /dev/null
model=models/devnet_r18_k24_96x320
py=${PYTHON:-/usr/bin/python3}
out=runs/depth_ceiling
mkdir -p "$out"
printf 'map:\n  enabled: false\n' > "$out/network.yaml"
printf 'oracle_depth: true\nmap:\n  enabled: false\n' > "$out/oracle.yaml"
syn=runs/pipeline_bench/synthetic_200
[ -f $syn/poses/00.txt ] ||
  "$devo" synth --out $syn --frames 200 --seed 301 --preset small --supersample 1 > /dev/null
kitti=../shared/data/kitti_odometry_06_excerpt
cases=("synthetic_301 $syn/sequences/00 $syn/poses/00.txt image_2 50")
if [ -d $kitti/sequences/06 ]; then
  # A sequence folder with the excerpt's images (links) and stereo depth as depth_2/.
  [ -f $out/k06/sequences/06/depth_2/000050.png ] ||
    "$py" tools/stereo_depth.py $kitti/sequences/06 $out/k06/sequences/06
  cases+=("kitti_06 $out/k06/sequences/06 $kitti/poses/06.txt image_0 10")
else
  echo "(no ../shared/data/kitti_odometry_06_excerpt: the KITTI rows are skipped)"
fi
ate() { "$py" -c "import json,sys; e=json.load(open(sys.argv[1]))['eval']; \
print(f\"{e['ate_rmse_m']['refined']:.3f} m (chain {e['ate_rmse_m']['raw']:.3f})\")" "$1"; }
for c in "${cases[@]}"; do
  read -r name seq gt images _ <<< "$c"
  for depth in network oracle; do
    rm -rf "$out/${name}_$depth"
    "$devo" run --sequence "$seq" --gt "$gt" --model $model --config "$out/$depth.yaml" \
      --out "$out/${name}_$depth" > "$out/${name}_$depth.log" 2>&1 ||
      { tail -5 "$out/${name}_$depth.log"; exit 1; }
    printf '%-14s %-8s depth: ATE sim3 %s\n' "$name" "$depth" "$(ate "$out/${name}_$depth/summary.json")"
  done
done
for c in "${cases[@]}"; do
  read -r name seq gt images segment <<< "$c"
  frames=()
  for f in "$seq/$images"/*.png; do
    n=$(basename "$f" .png)
    [ $((10#$n % 5)) -eq 0 ] && frames+=("$f")
  done
  rm -rf "$out/${name}_netdepth"
  fx=()
  [ "$name" = kitti_06 ] && fx=(--fx "$(awk '/^P0:/{print $2}' "$seq/calib.txt")")
  "$devo" depth --model $model --image "${frames[@]}" "${fx[@]}" --out "$out/${name}_netdepth" > /dev/null
  echo "== $name: depth against the network's, per region"
  truth=()
  [ "$name" = kitti_06 ] || truth=(--truth --max-depth 80)
  "$py" tools/stereo_depth.py "$seq" - --compare "$out/${name}_netdepth" "${truth[@]}" | sed -n '1p;$p'
  for depth in network oracle; do
    echo "== $name, $depth depth: segments"
    "$py" tools/trajectory_segments.py "$gt" "$out/${name}_$depth/trajectory.txt" "$segment"
  done
done

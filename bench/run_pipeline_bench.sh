#!/usr/bin/env bash
# The whole pipeline (`devo run`, refinement and mapping on) on synthetic 640x192 sequences:
# per-frame time of each stage, frames per second, the network-only bound (a second run with
# refinement and mapping off: DevNet depth and pose alone on 2 threads, on the first 200
# frames; a third on one thread, as the pipeline runs them) and the peak resident memory, for
# each length given, so that growth with sequence length shows.
#   bench/run_pipeline_bench.sh [MODEL_DIR] [FRAMES...]     (default: the demo model, 200 2000)
# Sequences are made once under runs/pipeline_bench/ (seed 301, never used for training).
set -euo pipefail
cd "$(dirname "$0")/.."
model=${1:-models/devnet_r18_k24_96x320}
shift || true
lengths=("$@")
[ ${#lengths[@]} -gt 0 ] || lengths=(200 2000)
devo=${DEVO:-build/app/devo}  # DEVO=path runs another build (side by side with a baseline)
[ -x "$devo" ] || bash scripts/build.sh >/dev/null
out=runs/pipeline_bench
mkdir -p "$out"
for n in "${lengths[@]}"; do
  data=$out/synthetic_$n
  [ -f "$data/sequences/00/times.txt" ] ||
    "$devo" synth --out "$data" --frames "$n" --seed 301 --preset small --supersample 1 > /dev/null
  rm -rf "$out/run_$n"
  /usr/bin/time -f "%M" -o "$out/rss_$n.txt" \
    "$devo" run --sequence "$data/sequences/00" --gt "$data/poses/00.txt" --model "$model" \
    --out "$out/run_$n" > "$out/run_$n.log" 2>&1
  rm -rf "$out/net_$n"
  printf 'refine:\n  enabled: false\nmap:\n  enabled: false\n' > "$out/net_only.yaml"
  "$devo" run --sequence "$data/sequences/00" --model "$model" --max-frames 200 \
    --config "$out/net_only.yaml" --out "$out/net_$n" > "$out/net_$n.log" 2>&1 ||
    { cat "$out/net_$n.log"; exit 1; }
  # The networks alone on one LibTorch thread, as the pipeline runs them beside the solver.
  rm -rf "$out/net1_$n"
  printf 'threads: 1\nrefine:\n  enabled: false\nmap:\n  enabled: false\n' > "$out/net_one_thread.yaml"
  "$devo" run --sequence "$data/sequences/00" --model "$model" --max-frames 200 \
    --config "$out/net_one_thread.yaml" --out "$out/net1_$n" > "$out/net1_$n.log" 2>&1 ||
    { cat "$out/net1_$n.log"; exit 1; }
done
/usr/bin/python3 - "$out" "${lengths[@]}" <<'EOF'
import json, sys
out, lengths = sys.argv[1], sys.argv[2:]
print(f"{'frames':>6s} {'fps':>6s} {'net-only fps':>12s} {'1 thread':>8s} {'ratio':>5s} "
      f"{'depth ms':>9s} {'pose ms':>8s} "
      f"{'refine ms':>10s} {'track ms':>8s} {'cpu':>11s} {'map ms':>7s} {'keyframes':>9s} "
      f"{'peak RSS MB':>11s} {'tracking':>8s} {'map MB':>7s} {'RSS-map @200':>12s} {'@end':>6s}")
for n in lengths:
    s = json.load(open(f"{out}/run_{n}/summary.json"))
    ms, calls, frames = s["stage_ms"], s["stage_calls"], s["frames"]
    # Per frame: each stage's time per call times its calls per frame.
    per_frame = {k: ms[k] * calls[k] / frames for k in ms}
    cpu = {k: v * calls[k] / frames for k, v in s.get("stage_cpu_ms", {}).items()}
    cpu_text = f"{cpu['refine']:5.1f}/{cpu['track']:4.1f}" if cpu else "-"
    net_only = json.load(open(f"{out}/net_{n}/summary.json"))["fps"]
    net_one = json.load(open(f"{out}/net1_{n}/summary.json"))["fps"]
    rss = int(open(f"{out}/rss_{n}.txt").read().split()[-1]) / 1024
    mem = s["memory"]
    trace = mem["trace"]
    at200 = next((t for t in trace if t["frames"] >= 200), trace[-1])
    print(f"{frames:6d} {s['fps']:6.2f} {net_only:12.2f} {net_one:8.2f} "
          f"{s['fps'] / net_only:5.2f} {per_frame['depth']:9.1f} "
          f"{per_frame['pose']:8.1f} {per_frame['refine']:10.1f} {per_frame['track']:8.1f} "
          f"{cpu_text:>11s} {per_frame['map']:7.1f} "
          f"{s['keyframes']:9d} {rss:11.0f} {mem['peak_rss_tracking_mb']:8.0f} "
          f"{trace[-1]['map_mb']:7.0f} {at200['rss_mb'] - at200['map_mb']:12.0f} "
          f"{trace[-1]['rss_mb'] - trace[-1]['map_mb']:6.0f}")
print("peak RSS: the whole run (map export included); tracking: the peak before the map is\n"
      "exported; map MB: octree + cloud at the end; RSS-map: resident memory less the map's\n"
      "at frame 200 and at the end (what the streaming itself holds)")
print("stage times are per frame (time per call x calls per frame; with refine.overlap the\n"
      "network's run beside the solver); cpu: the refinement's and the tracking's CPU time per\n"
      "frame (their threads' clocks: the wall times also hold the waits for a core while the\n"
      "networks, the map and the keyframe writer run); net-only fps: the same frames with\n"
      "refinement and mapping off (DevNet depth and pose alone, 2 threads, first 200 frames);\n"
      "1 thread: the same on one LibTorch thread, as the pipeline runs them beside the solver\n"
      "(its share of the net-only fps bounds the pipeline's while the networks keep one\n"
      "thread); ratio: the pipeline's fps over the net-only fps")
EOF

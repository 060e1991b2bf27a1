// Map fusion speed: points per second of MapBuilder::Insert with devo's weighting (uncertainty
// test, colours into the ColorOcTree and the cloud) against plain insertPointCloud of the same
// rays (weighting off), on keyframes of a synthetic sequence with exact depth; the map memory
// is reported as a counter.
#include <benchmark/benchmark.h>

#include "core/synth/synthetic_sequence.h"
#include "mapping/map_builder.h"

namespace {

const std::vector<devo::MapKeyframe>& Keyframes() {
  static const std::vector<devo::MapKeyframe> frames = [] {
    devo::SynthOptions o = devo::SynthPreset("small");
    o.frames = 20;
    o.seed = 7;
    o.supersample = 1;
    const devo::SyntheticSequence seq(o);
    std::vector<devo::MapKeyframe> out;
    for (size_t i = 0; i < seq.size(); i += 2) {
      const devo::SynthFrame f = seq.Render(i);
      devo::MapKeyframe k;
      k.world_from_cam = f.world_from_cam;
      k.bgr = f.image;
      k.depth_m = f.depth_m;
      k.uncertainty_m = f.depth_m * 0.05;  // 5 %: every pixel passes the 30 % test
      k.camera = seq.camera();
      out.push_back(k);
    }
    return out;
  }();
  return frames;
}

void Fuse(benchmark::State& state, bool weighting) {
  const auto& frames = Keyframes();
  size_t points = 0, memory = 0;
  for (auto _ : state) {
    devo::MapSettings s;
    s.weighting = weighting;
    devo::MapBuilder map(s);
    for (const auto& k : frames) map.Insert(k);
    const devo::MapStats st = map.Stats();
    points += st.points_inserted;
    memory = st.memory_bytes;
  }
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
  state.counters["map_MB"] = static_cast<double>(memory) / 1e6;
}

void BM_FuseWeighted(benchmark::State& state) { Fuse(state, true); }
void BM_FusePlainInsertPointCloud(benchmark::State& state) { Fuse(state, false); }
BENCHMARK(BM_FuseWeighted)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_FusePlainInsertPointCloud)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();

// `devo synth` rendering speed: frames per second at 640x192 and at KITTI size (1242x375),
// 3x3 supersampling (the default), on all cores (cv::parallel_for_), and single-threaded as
// the baseline for the parallel speed-up.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "core/synth/synthetic_sequence.h"

namespace {

void BM_RenderFrame(benchmark::State& state) {
  devo::SynthOptions o;
  o.width = static_cast<int>(state.range(0));
  o.height = static_cast<int>(state.range(1));
  o.frames = 1000;
  o.seed = 1;
  const int threads = static_cast<int>(state.range(2));
  const int previous = cv::getNumThreads();
  cv::setNumThreads(threads);
  const devo::SyntheticSequence seq(o);
  size_t frame = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(seq.Render(frame));
    frame = (frame + 37) % seq.size();
  }
  cv::setNumThreads(previous);
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)
    ->ArgNames({"w", "h", "threads"})
    ->Args({640, 192, 1})
    ->Args({640, 192, 2})
    ->Args({1242, 375, 1})
    ->Args({1242, 375, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();

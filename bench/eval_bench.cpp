// `devo eval` speed on KITTI 00 (4541 poses, ground truth against the ORB-SLAM estimate):
// reading both files, each metric alone, and everything together (what `devo eval` does,
// without printing). Run bench/run_eval_bench.sh to see it beside the NumPy implementation.
//
// The data folder defaults to ../shared/data; set DEVO_SHARED_DATA to point elsewhere.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>

#include "core/eval/evaluate.h"
#include "core/io/trajectory_io.h"

namespace {

std::filesystem::path Data(const char* relative) {
  const char* env = std::getenv("DEVO_SHARED_DATA");
  return std::filesystem::path(env ? env : DEVO_SHARED_DATA) / relative;
}

constexpr const char* kGt = "kitti_gt_poses/poses/00.txt";
constexpr const char* kEst = "reference_estimates/evo_KITTI_00/KITTI_00_ORB.txt";

bool HaveData(benchmark::State& state) {
  if (std::filesystem::exists(Data(kGt)) && std::filesystem::exists(Data(kEst))) return true;
  state.SkipWithError("KITTI 00 fixtures absent (set DEVO_SHARED_DATA)");
  return false;
}

void BM_ReadBothTrajectories(benchmark::State& state) {
  if (!HaveData(state)) return;
  for (auto _ : state) {
    benchmark::DoNotOptimize(devo::ReadTrajectory(Data(kGt)));
    benchmark::DoNotOptimize(devo::ReadTrajectory(Data(kEst)));
  }
}
BENCHMARK(BM_ReadBothTrajectories)->Unit(benchmark::kMillisecond);

void BM_EvaluateAllMetrics(benchmark::State& state) {
  if (!HaveData(state)) return;
  const devo::Trajectory gt = devo::ReadTrajectory(Data(kGt));
  const devo::Trajectory est = devo::ReadTrajectory(Data(kEst));
  devo::EvalOptions o;
  o.align = static_cast<devo::AlignMode>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(devo::EvaluateSequence(gt, est, o, "00"));
}
BENCHMARK(BM_EvaluateAllMetrics)
    ->Arg(static_cast<int>(devo::AlignMode::kSim3))
    ->ArgName("sim3")
    ->Unit(benchmark::kMillisecond);

void BM_ReadAndEvaluate(benchmark::State& state) {
  if (!HaveData(state)) return;
  devo::EvalOptions o;
  o.align = devo::AlignMode::kSim3;
  for (auto _ : state) {
    const devo::Trajectory gt = devo::ReadTrajectory(Data(kGt));
    const devo::Trajectory est = devo::ReadTrajectory(Data(kEst));
    benchmark::DoNotOptimize(devo::EvaluateSequence(gt, est, o, "00"));
  }
}
BENCHMARK(BM_ReadAndEvaluate)->Unit(benchmark::kMillisecond);

void BM_KittiSegmentsOnly(benchmark::State& state) {
  if (!HaveData(state)) return;
  const devo::Trajectory gt = devo::ReadTrajectory(Data(kGt));
  const devo::Trajectory est = devo::ReadTrajectory(Data(kEst));
  std::vector<int64_t> frames(gt.size());
  for (size_t i = 0; i < frames.size(); ++i) frames[i] = static_cast<int64_t>(i);
  devo::KittiMetricOptions o;
  o.precision = state.range(0) == 0 ? devo::Precision::kFloat : devo::Precision::kDouble;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        devo::ComputeSegmentErrors(gt.world_from_cam, frames, est.world_from_cam, o));
  }
}
BENCHMARK(BM_KittiSegmentsOnly)->Arg(0)->Arg(1)->ArgName("double")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

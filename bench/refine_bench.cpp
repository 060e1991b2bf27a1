// The two solves of the direct backend on identical problems, so that variants can be compared
// side by side.
//
// BM_WindowSolve: the window solve alone (`WindowRefiner::Refine`, the pipeline's default keys):
// six keyframes of a synthetic 640x192 street, their depth as a network gives it (a per-keyframe
// scale off by a few percent and a smooth error of about 10 %, uncertainty 10 %), poses perturbed
// by 5 cm and 0.3 deg, priors from the true relative motion, and the front keyframe marginalised as
// in every full window of a run. Each iteration restores the same initial state, so variants of the
// backend can be compared side by side on identical problems; the counters give the points,
// residual blocks and the relative-pose error after the solve (the same problem must give the same
// answer).
//
// BM_Track: one frame tracked against a keyframe (`FrameTracker::Track`, the default keys:
// three levels, the rotation hypotheses) with the keyframe's exact depth, the guess 5 cm and
// 0.3 deg off the true motion.
//   build/bench/refine_bench [--benchmark_repetitions=N] [--benchmark_filter=Track]
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "core/refine/frame_tracker.h"
#include "core/refine/window_refiner.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

constexpr int kFrames = 6;

// Depth as a network's: exact depth times a per-keyframe scale and a smooth field (a few
// cosines over the image), so that the solve has inverse depths to move.
cv::Mat NetworkLike(const cv::Mat& depth, double scale, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> phase(0, 2 * M_PI);
  const double p1 = phase(*rng), p2 = phase(*rng);
  cv::Mat out = depth.clone();
  for (int y = 0; y < out.rows; ++y) {
    auto* row = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      const double field =
          0.07 * std::cos(6.0 * x / out.cols + p1) + 0.05 * std::cos(4.0 * y / out.rows + p2);
      row[x] = static_cast<float>(row[x] * scale * (1.0 + field));
    }
  }
  return out;
}

struct Fixture {
  RefineOptions options;
  RefineProblem problem;
  std::vector<Pose> truth, start;
  std::vector<std::vector<double>> rho;  // each keyframe's initial inverse depths

  Fixture() {
    SynthOptions so = testing::StaticStreet(301, kFrames);
    so.supersample = 1;
    const SyntheticSequence seq(so);
    problem.camera = seq.camera();
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n01(0.0, 1.0);
    for (int i = 0; i < kFrames; ++i) {
      const SynthFrame f = seq.Render(static_cast<size_t>(i));
      RefineFrame r;
      r.id = static_cast<size_t>(i);
      r.grey = testing::GreyF(f.image);
      r.depth_m = NetworkLike(f.depth_m, 1.0 + 0.03 * n01(rng), &rng);
      r.uncertainty_m = 0.1 * r.depth_m;
      r.data = BuildKeyframeData(r.grey, r.depth_m, r.uncertainty_m, problem.camera,
                                 options.pyramid_levels, options.points());
      truth.push_back(f.world_from_cam);
      Pose p = f.world_from_cam;
      if (i > 0) {
        p = testing::Perturbed(p, 0.05, 0.3, &rng);
        r.prior_prev_from_this = InverseRigid(truth[i - 1]) * truth[i];
        r.has_prior = true;
      }
      start.push_back(p);
      r.world_from_cam = p;
      std::vector<double> rh;
      for (const auto& pt : r.data->points) rh.push_back(pt.rho);
      rho.push_back(rh);
      problem.frames.push_back(r);
    }
    problem.marginalize_front = true;
  }

  void Reset() {
    for (size_t i = 0; i < problem.frames.size(); ++i) {
      auto& f = problem.frames[i];
      f.world_from_cam = start[i];
      f.a = 1;
      f.b = 0;
      for (size_t k = 0; k < rho[i].size(); ++k) f.data->points[k].rho = rho[i][k];
    }
    problem.prior = MarginalPrior();
  }

  // Mean relative-pose translation error of consecutive keyframes (m).
  double Error() const {
    double sum = 0;
    for (size_t i = 1; i < truth.size(); ++i) {
      const Pose rt = InverseRigid(truth[i - 1]) * truth[i];
      const Pose re =
          InverseRigid(problem.frames[i - 1].world_from_cam) * problem.frames[i].world_from_cam;
      sum += (InverseRigid(rt) * re).topRightCorner<3, 1>().norm();
    }
    return sum / static_cast<double>(truth.size() - 1);
  }
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

void BM_WindowSolve(benchmark::State& state) {
  Fixture& f = Shared();
  const auto refiner = MakeCeresRefiner(f.options);
  RefineSummary s;
  f.Reset();
  const double before = f.Error();
  for (auto _ : state) {
    state.PauseTiming();
    f.Reset();
    state.ResumeTiming();
    s = refiner->Refine(&f.problem);
    benchmark::DoNotOptimize(s);
  }
  state.counters["points"] = s.points;
  state.counters["residual_blocks"] = s.photometric_residuals;
  state.counters["iterations"] = s.iterations;
  state.counters["err_before_mm"] = 1000 * before;
  state.counters["err_after_mm"] = 1000 * f.Error();
  state.counters["prior_rows"] = static_cast<double>(f.problem.prior.jacobian.rows());
  if (!s.usable) state.SkipWithError(s.message.c_str());
}
BENCHMARK(BM_WindowSolve)->Unit(benchmark::kMillisecond)->MinTime(3.0);

struct TrackFixture {
  TrackOptions options;
  std::shared_ptr<KeyframeData> keyframe;
  std::vector<PyramidLevel> frame;
  Pose truth, guess;  // keyframe_from_frame

  TrackFixture() {
    SynthOptions so = testing::StaticStreet(301, 2);
    so.supersample = 1;
    const SyntheticSequence seq(so);
    const SynthFrame a = seq.Render(0), b = seq.Render(1);
    std::mt19937_64 rng(11);
    keyframe = BuildKeyframeData(testing::GreyF(a.image), a.depth_m, 0.1 * a.depth_m, seq.camera(),
                                 options.levels, RefineOptions().points());
    frame = BuildPyramid(testing::GreyF(b.image), seq.camera(), options.levels);
    truth = InverseRigid(a.world_from_cam) * b.world_from_cam;
    guess = testing::Perturbed(truth, 0.05, 0.3, &rng);
  }
};

void BM_Track(benchmark::State& state) {
  static const TrackFixture f;
  const auto tracker = MakeCeresTracker(f.options);
  TrackResult r;
  for (auto _ : state) {
    r = tracker->Track(*f.keyframe, 1, 0, f.frame, f.guess, 1, 0);
    benchmark::DoNotOptimize(r);
  }
  const Pose e = InverseRigid(f.truth) * r.keyframe_from_frame;
  state.counters["points"] = r.points;
  state.counters["err_mm"] = 1000 * e.topRightCorner<3, 1>().norm();
  state.counters["guess_err_mm"] =
      1000 * (InverseRigid(f.truth) * f.guess).topRightCorner<3, 1>().norm();
  if (!r.ok) state.SkipWithError(r.message.c_str());
}
BENCHMARK(BM_Track)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace devo

BENCHMARK_MAIN();

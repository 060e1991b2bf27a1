#!/usr/bin/env bash
# The test suite built with AddressSanitizer + UndefinedBehaviorSanitizer (gcc), in build-asan/.
# Any finding fails the run: UBSan does not recover, ASan aborts, LeakSanitizer is on.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR=$PWD
# Objects with debug info (-g): without this ccache hashes the folder, and a clean clone in
# another folder (CI) would compile everything again.
export CCACHE_NOHASHDIR=1
generator=()
command -v ninja >/dev/null && [ ! -f build-asan/CMakeCache.txt ] && generator=(-G Ninja)
# -g1: line tables and function names, what a sanitizer's stack trace prints, without -g's type
# and variable records, which LibTorch's and Ceres' headers make large; gcc's code is the same
# at any -g level, and the optimisation stays -O2. In pairs of compiles here (2026-12-22, both
# sanitizers, a machine whose speed drifts) core/net/devnet.cpp took 74 -> 35 s and 88 -> 59 s,
# core/refine/ceres/ceres_refiner.cpp 108 -> 57 s in a quiet pair and no less in one made beside
# other work. The whole build, cold, took 39 min, partly beside other work; the suite 23 min.
cmake -S . -B build-asan "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEVO_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DDEVO_BUILD_TESTS=ON >/dev/null
cmake --build build-asan --parallel "$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/sanitizer/lsan.supp
# Sixteen tests run LibTorch's training loop for tens of steps (minutes under ASan, little of it
# devo's own code; the crash-resume one took 296 s here), three of them as groups of devo
# processes (the data-parallel ones; ProcessGroup.* and DataParallelStep.* cover the same code
# in one process and do run here), nine the early-stopping, frozen-statistics, frozen-pose, distillation, weight-blend, forgetting-guard and adaptation loops
# (EarlyStopping.TheTimeLimitEndsTrainingWithAModel, one step, covers their code here): they
# run in the Release suite only,
# which keeps CI inside its time; DEVO_SANITIZE_ALL=1 (scripts/nightly.sh) runs them here too.
heavy='Objective.GradientsFiniteAndOneTripletOverfits|Trainer.ResumeContinuesExactly'
heavy+='|CrashResume.TrainKilledThenResumedEqualsUninterrupted'
heavy+='|DistributedTrain.TwoRanksOfTwoEqualOneProcessOfFourAndResumeIsExact'
heavy+='|DistributedTrain.ARankThatDiesOrHangsStopsTheOtherWithinTheTimeout'
heavy+='|DistributedTrain.ASignalToOneRankStopsTheGroupAfterTheSameStepAndResumeFinishesIt'
heavy+='|EarlyStopping.TheFinalModelIsTheBestEvaluatedAndTheLogHasEveryEvaluation'
heavy+='|EarlyStopping.PatienceEndsATrainingThatNoLongerImproves'
heavy+='|EarlyStopping.AStoppedRunResumesToTheSameBestModel'
heavy+='|EarlyStopping.FrozenBatchNormKeepsTheInitialModelsStatistics'
heavy+='|EarlyStopping.AFrozenPoseNetworkKeepsTheInitialWeightsWhileDepthLearns'
heavy+='|EarlyStopping.DistillationKeepsTheReplayedFramesDepthNearTheInitialModels'
heavy+='|EarlyStopping.InitBlendMixesTheInitialAndTheTrainedWeights'
heavy+='|EarlyStopping.TheForgettingGuardRaisesTheShareUntilTheCheckIsWithinBudget'
heavy+='|Adapt.FitsTheSequenceKeepsTheMetricScaleAndLeavesTheModelAlone'
heavy+='|CrashResume.OnlineAdaptiveRunIsDeterministicAndResumesExactly'
# Five more repeat under the sanitizers what shorter tests there cover, at minutes each on a
# slow 2-core machine (CI's, 2026-12-20, partly beside other work: 43 to 260 s each): a longer refinement run with
# marginalisation, two more refinement scenarios (CeresRefiner.ExactPosesStayAndCostIsSmall
# and the marginalization/photometric unit tests run the same cost functions), the demo
# (the other Cli.* tests run each stage) and a SIGKILLed run resumed (FaultInjection.* resume a
# run with --resume here).
heavy+='|CeresRefiner.MarginalisationReducesDriftOverALongerRun'
heavy+='|CeresRefiner.FreeInverseDepthsUndoTheNetworksDepthErrors'
heavy+='|CeresRefiner.PhotometricSigmaWeighsImagesAgainstThePrior'
heavy+='|Cli.DemoRunsTheWholePipeline'
heavy+='|CrashResume.RunKilledThenResumedEqualsUninterrupted'
exclude=(-E "$heavy")
[ "${DEVO_SANITIZE_ALL:-0}" = 1 ] && exclude=()
ctest --test-dir build-asan --output-on-failure --parallel "$(nproc)" --timeout 900 "${exclude[@]}"

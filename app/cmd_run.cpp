// `devo run`: the odometry pipeline on one sequence (app/run_pipeline.h).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "app/commands.h"
#include "app/run_pipeline.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterRun(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Visual odometry on a sequence: DevNet depth and pose, every frame tracked directly "
      "against the newest keyframe, a Ceres sliding window with free inverse depths and "
      "marginalisation, OctoMap/point-cloud map, KITTI trajectory and error report");
  cmd->add_option("--sequence", a->sequence,
                  "Sequence folder (KITTI odometry layout), or a dataset root with --seq")
      ->required();
  cmd->add_option("--seq", a->seq, "Sequence id under a dataset root (e.g. 09)");
  cmd->add_option("--model", a->model, "Model folder (meta.json, model.pt)")->required();
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--gt", a->gt, "Ground-truth poses (KITTI): writes eval.txt/json and plots");
  cmd->add_option("--config", a->config, "YAML run config (see configs/kitti_odometry.yaml)");
  cmd->add_option("--max-frames", a->max_frames, "Process only the first N frames");
  cmd->add_flag("--resume", a->resume, "Continue a stopped run from its last saved state");
  cmd->callback([a] {
    const RunResult r = RunPipeline(*a);
    std::printf("run: %zu frames in %.1f s (%.2f frames/s); outputs in %s\n", r.frames, r.seconds,
                r.fps, a->out.c_str());
    if (r.evaluated) {
      std::printf(
          "ATE (sim3) %.3f m refined vs %.3f m raw chain; RPE(1) %.4f m / %.4f deg "
          "refined vs %.4f m / %.4f deg raw\n",
          r.ate_refined_m, r.ate_raw_m, r.rpe_t_refined_m, r.rpe_r_refined_deg, r.rpe_t_raw_m,
          r.rpe_r_raw_deg);
    }
  });
}

}  // namespace devo::app

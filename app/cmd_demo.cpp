// `devo demo`: the whole pipeline on the embedded default. Makes (or reuses) a synthetic
// sequence under sequences/, runs DevNet depth and pose with the bundled demo model, the Ceres
// window refinement and the mapping, evaluates against the exact ground truth, and prints
// where everything is.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "app/commands.h"
#include "app/run_pipeline.h"
#include "app/source_tree.h"
#include "core/common/error.h"
#include "core/common/log.h"
#include "core/config/config_reader.h"
#include "core/synth/synthetic_sequence.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterDemo(CLI::App& app) {
  struct Args {
    fs::path sequences;
    fs::path out = "runs/demo";
    fs::path model;
    int frames = 80;
    uint64_t seed = 101;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "The whole pipeline on the embedded default: a synthetic street sequence (made once under "
      "sequences/), the bundled DevNet demo model, the direct backend, OctoMap + point cloud, and "
      "the error report against the exact ground truth");
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--model", a->model, "Model folder (default: models/devnet_r18_k24_96x320)");
  cmd->add_option(
      "--sequences", a->sequences,
      "Where the demo sequence is made and kept (default: sequences/ of the source tree)");
  cmd->add_option("--frames", a->frames, "Frames of the demo sequence")->capture_default_str();
  cmd->add_option("--seed", a->seed,
                  "Seed of the demo sequence (101: never used for training the demo model)")
      ->capture_default_str();
  cmd->callback([a] {
    const fs::path model = a->model.empty() ? BundledModel() : a->model;
    const fs::path seq_root = a->sequences.empty() ? SourceTree() / "sequences" : a->sequences;
    const fs::path data = seq_root / fmt::format("synthetic_s{}_{}", a->seed, a->frames);
    const fs::path seq_dir = data / "sequences" / "00";
    if (!fs::exists(data / "poses" / "00.txt")) {
      SynthOptions o = SynthPreset("small");
      o.frames = a->frames;
      o.seed = a->seed;
      o.sequence = "00";
      log::Info(fmt::format("demo: making the synthetic sequence {} (once)", data.string()));
      WriteKittiSequence(SyntheticSequence(o), data);
    } else {
      log::Info(fmt::format("demo: reusing {}", data.string()));
    }
    RunArgs args;
    args.sequence = seq_dir;
    args.model = model;
    args.out = a->out;
    args.gt = data / "poses" / "00.txt";
    args.resume = fs::exists(a->out / "state.json");
    if (args.resume) {
      // A finished or interrupted earlier demo: start afresh so numbers match this build.
      fs::remove(a->out / "state.json");
      args.resume = false;
    }
    const RunResult r = RunPipeline(args);
    std::printf(
        "\ndemo: %zu frames at %.2f frames/s (%.1f s)\n"
        "  ATE (sim3)     refined %.3f m   raw pose-network chain %.3f m\n"
        "  RPE(1) trans   refined %.4f m   raw %.4f m\n"
        "  RPE(1) rot     refined %.4f deg raw %.4f deg\n"
        "  outputs in %s: trajectory.txt (KITTI), trajectory_tum.txt, eval.txt, plots/,\n"
        "  map.bt / map.ot (octovis), cloud.pcd / cloud.ply (pcl_viewer, CloudCompare), "
        "summary.json\n",
        r.frames, r.fps, r.seconds, r.ate_refined_m, r.ate_raw_m, r.rpe_t_refined_m, r.rpe_t_raw_m,
        r.rpe_r_refined_deg, r.rpe_r_raw_deg, a->out.c_str());
  });
}

}  // namespace devo::app

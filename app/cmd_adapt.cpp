// `devo adapt`: self-supervised adaptation of a model to the user's own sequence (app/adapt.h).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>

#include "app/adapt.h"
#include "app/commands.h"
#include "app/source_tree.h"
#include "app/stop_signal.h"
#include "core/common/error.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterAdapt(CLI::App& app) {
  auto a = std::make_shared<AdaptRequest>();
  CLI::App* cmd = app.add_subcommand(
      "adapt",
      "Fine-tune a model on the frames of your own sequence with the paper's self-supervised "
      "objective (no ground truth read), with synthetic replay against forgetting, early "
      "stopping and the metric scale anchored to the original model");
  cmd->add_option("--sequence", a->sequence,
                  "KITTI odometry sequence folder (or a dataset root with --seq), or a KITTI raw "
                  "drive folder (<date>/<drive>_sync)")
      ->required();
  cmd->add_option("--seq", a->seq, "Sequence id under a dataset root (e.g. 09)");
  cmd->add_option("--camera", a->camera, "Camera (2: left colour; grey 0 where 2 is absent)")
      ->capture_default_str()
      ->check(CLI::Range(0, 3));
  cmd->add_option("--model", a->model,
                  "Model to adapt (left unchanged); default: the bundled "
                  "models/devnet_r18_k24_96x320");
  cmd->add_option("--out", a->out,
                  "Adapted model folder to write (meta.json, model.pt, adapt.json)")
      ->required();
  cmd->add_option("--work", a->work,
                  "Training folder (checkpoints for --resume, log); default: OUT.adapt");
  auto* steps = cmd->add_option("--steps", a->steps,
                                "At most this many steps (default 600; early stopping may end "
                                "sooner)")
                    ->check(CLI::PositiveNumber);
  cmd->add_option("--minutes", a->minutes, "At most this much training time")
      ->check(CLI::PositiveNumber)
      ->excludes(steps);
  cmd->add_option("--config", a->config,
                  "Train config YAML over the adaptation defaults (configs/adapt.yaml)");
  cmd->add_option("--threads", a->threads, "LibTorch threads (overrides optim.threads)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--resume", a->resume, "Continue a stopped adaptation from its newest checkpoint");
  cmd->callback([a] {
    if (a->model.empty()) a->model = BundledModel();
    if (a->minutes > 0) a->steps = 1000000;  // the clock decides
    InstallStopHandlers();
    a->stop_requested = [] { return StopSignal() != 0; };
    const AdaptResult r = Adapt(*a);
    if (r.stopped) {
      throw Stopped(StopSignal() != 0 ? StopSignal() : SIGTERM,
                    fmt::format("{}: stopped after step {}; --resume continues",
                                SignalName(StopSignal() != 0 ? StopSignal() : SIGTERM), r.steps));
    }
    std::printf(
        "adapted in %lld steps (%s; best at step %lld) in %.1f s: objective on the sequence "
        "%.5f -> %.5f; scale %.4g m a unit (anchored to the original model)\nmodel: %s\n",
        static_cast<long long>(r.steps), r.stop_reason.c_str(), static_cast<long long>(r.best_step),
        r.seconds, r.loss_before, r.loss_after, r.metres_per_unit, r.model_dir.string().c_str());
  });
}

}  // namespace devo::app

// `devo train`: self-supervised DevNet training (core/train/trainer.h).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>

#include "app/commands.h"
#include "app/stop_signal.h"
#include "core/common/error.h"
#include "core/config/config_reader.h"
#include "core/config/train_config.h"
#include "core/train/trainer.h"

namespace devo::app {
namespace fs = std::filesystem;

void RegisterTrain(CLI::App& app) {
  struct Args {
    fs::path data, out, config;
    std::string split;
    std::vector<std::string> seqs;
    int64_t steps = -1;
    int threads = 0;
    bool resume = false;
    train::DistributedOptions dist;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train", "Self-supervised DevNet training (paper losses) with checkpoints and --resume");
  cmd->add_option("--data", a->data,
                  "Dataset root (KITTI odometry layout, as devo synth writes, "
                  "or KITTI raw)")
      ->required();
  cmd->add_option("--split", a->split,
                  "A Monodepth2/Eigen split file (KITTI raw), or 'odometry' for a KITTI odometry "
                  "root (default: data.kind of the config)");
  cmd->add_option("--seqs", a->seqs, "Odometry sequences to train on (default: all)")
      ->delimiter(',');
  cmd->add_option("--out", a->out, "Output folder (checkpoints, log, final model)")->required();
  cmd->add_option("--config", a->config, "YAML training config (see configs/)");
  cmd->add_option("--steps", a->steps, "Stop after this many steps (overrides optim.max_steps)");
  cmd->add_flag("--resume", a->resume, "Continue from the newest checkpoint in --out");
  cmd->add_option("--threads", a->threads,
                  "LibTorch threads of this process (overrides optim.threads)")
      ->check(CLI::PositiveNumber);
  auto* dp = "Data-parallel training (every rank runs devo train with the same options)";
  cmd->add_option("--world-size", a->dist.world_size,
                  "Processes in the training group; optim.batch_size is the global batch, split "
                  "equally over them (default 1: no group)")
      ->envname("WORLD_SIZE")
      ->group(dp)
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rank", a->dist.rank,
                  "This process's rank, 0..world-size-1; rank 0 writes --out")
      ->envname("RANK")
      ->group(dp)
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--master-addr", a->dist.master_addr,
                  "Address of rank 0, which hosts the rendezvous store")
      ->envname("MASTER_ADDR")
      ->group(dp)
      ->capture_default_str();
  cmd->add_option("--master-port", a->dist.master_port, "TCP port of rank 0's store")
      ->envname("MASTER_PORT")
      ->group(dp)
      ->capture_default_str();
  cmd->add_option("--dist-timeout", a->dist.timeout_s,
                  "Seconds a rank waits for the others (joining, each collective) before it "
                  "stops with exit code 3")
      ->group(dp)
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([a] {
    ConfigReader reader;
    if (!a->config.empty()) reader = ConfigReader::FromFile(a->config);
    TrainConfig config = ReadTrainConfig(reader);
    config.data.root = a->data.string();
    if (!a->split.empty()) {
      if (a->split == "odometry") {
        config.data.kind = "odometry";
      } else {
        config.data.kind = "kitti_raw";
        config.data.split = a->split;
      }
    }
    if (!a->seqs.empty()) config.data.sequences = a->seqs;
    if (a->steps >= 0) config.optim.max_steps = a->steps;
    if (a->threads > 0) config.optim.threads = a->threads;
    InstallStopHandlers();
    train::TrainHooks hooks;
    hooks.stop_requested = [] { return StopSignal() != 0; };
    const train::TrainSummary s = train::RunTraining(config, a->out, a->resume, hooks, a->dist);
    if (s.stopped) {
      // In a group, a rank that was not signalled itself stops with the one that was.
      throw Stopped(
          StopSignal() != 0 ? StopSignal() : SIGTERM,
          fmt::format("{}: stopped after step {}; checkpoint and log written to {} "
                      "(--resume continues)",
                      StopSignal() != 0 ? SignalName(StopSignal()) : "another rank's signal",
                      s.steps, a->out.string()));
    }
    if (a->dist.rank != 0) {
      std::printf("rank %d of %d: trained %lld steps with the group; rank 0 wrote %s\n",
                  a->dist.rank, a->dist.world_size, static_cast<long long>(s.steps),
                  a->out.string().c_str());
      return;
    }
    std::printf(
        "trained %lld steps (%lld skipped as non-finite) in %.1f s, %.2f samples/s; "
        "final loss %.4f\nmodel: %s\n",
        static_cast<long long>(s.steps), static_cast<long long>(s.bad_steps), s.seconds,
        s.samples_per_s, s.final_loss, s.model_dir.string().c_str());
  });
}

}  // namespace devo::app

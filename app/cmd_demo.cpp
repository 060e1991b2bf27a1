#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "app/commands.h"
#include "app/eval_command.h"
#include "core/common/error.h"

namespace devo::app {
namespace fs = std::filesystem;

// Until the odometry pipeline lands, the demo evaluates the bundled synthetic example: a
// 1.3 km car-like ground truth and a drifting, scale-free estimate of it (examples/, made by
// tools/make_example_trajectories.py).
void RegisterDemo(CLI::App& app) {
  auto example = std::make_shared<fs::path>(fs::path(DEVO_SOURCE_DIR) / "examples");
  auto out = std::make_shared<fs::path>("runs/demo");
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "Run devo on its embedded default. For now: evaluate the bundled synthetic trajectory "
      "example (sim3 alignment), with plots and JSON");
  cmd->add_option("--example", *example, "Folder with the example gt.txt and est.txt")
      ->capture_default_str();
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  cmd->callback([=] {
    EvalCommandOptions o;
    o.gt = *example / "synthetic_gt.txt";
    o.est = *example / "synthetic_est.txt";
    o.name = "synthetic";
    o.eval.align = AlignMode::kSim3;
    o.plot_dir = *out / "plots";
    o.json_path = *out / "eval.json";
    o.text_path = *out / "eval.txt";
    RunEvalCommand(o);
    std::printf("\ndemo: results in %s (eval.txt, eval.json, plots/)\n", out->c_str());
  });
}

}  // namespace devo::app

// Subcommand registration. Each Register* adds one CLI11 subcommand whose callback does the
// work; errors propagate as exceptions to main(), which alone chooses exit codes.
#pragma once

namespace CLI {
class App;
}

namespace devo::app {

void RegisterEval(CLI::App& app);
void RegisterDemo(CLI::App& app);
void RegisterSynth(CLI::App& app);
void RegisterDepth(CLI::App& app);
void RegisterInitModel(CLI::App& app);
void RegisterImportWeights(CLI::App& app);
void RegisterTrain(CLI::App& app);
void RegisterRun(CLI::App& app);
void RegisterMap(CLI::App& app);
void RegisterEvalDepth(CLI::App& app);
void RegisterCalibrate(CLI::App& app);
void RegisterAdapt(CLI::App& app);

}  // namespace devo::app

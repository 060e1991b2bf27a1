// devo: DevNet visual odometry and mapping. This is the only place that parses argv, catches
// exceptions and chooses exit codes: 0 success, 2 bad input (file, line and reason on one
// line), 3 a peer process of a distributed training stopped or cannot be reached, 1 anything
// else.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "app/commands.h"
#include "app/stop_signal.h"
#include "core/common/error.h"
#include "core/common/log.h"

int main(int argc, char** argv) {
  CLI::App app{"devo: DevNet monocular visual odometry, mapping and trajectory evaluation"};
  app.set_version_flag("--version", std::string("devo ") + DEVO_VERSION);
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Print debug messages");
  devo::app::RegisterEval(app);
  devo::app::RegisterDemo(app);
  devo::app::RegisterSynth(app);
  devo::app::RegisterDepth(app);
  devo::app::RegisterInitModel(app);
  devo::app::RegisterImportWeights(app);
  devo::app::RegisterRun(app);
  devo::app::RegisterMap(app);
  devo::app::RegisterTrain(app);
  devo::app::RegisterEvalDepth(app);
  devo::app::RegisterCalibrate(app);
  devo::app::RegisterAdapt(app);
  app.parse_complete_callback(
      [&] { devo::log::SetLevel(verbose ? devo::log::Level::kDebug : devo::log::Level::kInfo); });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::fprintf(stderr, "devo: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const devo::app::Stopped& e) {
    std::fprintf(stderr, "devo: %s\n", e.what());
    return 128 + e.signal();
  } catch (const devo::InputError& e) {
    std::fprintf(stderr, "devo: error: %s\n", e.what());
    return 2;
  } catch (const devo::DataError& e) {
    std::fprintf(stderr, "devo: error: %s\n", e.what());
    return 2;
  } catch (const devo::PeerError& e) {
    std::fprintf(stderr, "devo: error: %s\n", e.what());
    return 3;
  } catch (const devo::ContractError& e) {
    std::fprintf(stderr, "devo: internal error (please report): %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    // Anything else is a bug; LibTorch appends a C++ backtrace to what(): keep its first line.
    const std::string what = e.what();
    std::fprintf(stderr, "devo: internal error (please report): %s\n",
                 what.substr(0, what.find('\n')).c_str());
    return 1;
  }
  return 0;
}

// libFuzzer target: YAML configs (the one loader, then the run and training option readers).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/error.h"
#include "core/config/config_reader.h"
#include "core/config/run_config.h"
#include "core/config/train_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    devo::ConfigReader run = devo::ConfigReader::FromText(text, "run.yaml");
    devo::ConfigReader train = run;
    try {
      (void)devo::ReadRunConfig(run);
    } catch (const devo::InputError&) {
    }
    (void)devo::ReadTrainConfig(train);
  } catch (const devo::InputError&) {
  }
  return 0;
}

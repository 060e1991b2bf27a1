#include "core/common/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace devo::log {
namespace {

spdlog::logger& Logger() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("devo");
    l->set_pattern("[%H:%M:%S] %^%l%$: %v");
    return l;
  }();
  return *logger;
}

}  // namespace

void SetLevel(Level level) {
  switch (level) {
    case Level::kDebug:
      Logger().set_level(spdlog::level::debug);
      break;
    case Level::kInfo:
      Logger().set_level(spdlog::level::info);
      break;
    case Level::kWarn:
      Logger().set_level(spdlog::level::warn);
      break;
    case Level::kError:
      Logger().set_level(spdlog::level::err);
      break;
    case Level::kOff:
      Logger().set_level(spdlog::level::off);
      break;
  }
}

void Debug(const std::string& message) { Logger().debug(message); }
void Info(const std::string& message) { Logger().info(message); }
void Warn(const std::string& message) { Logger().warn(message); }
void Error(const std::string& message) { Logger().error(message); }

}  // namespace devo::log

// The logging facade: one place that decides where messages go (stderr through spdlog), so
// library code logs without including spdlog.
#pragma once

#include <string>

namespace devo::log {

enum class Level { kDebug, kInfo, kWarn, kError, kOff };

void SetLevel(Level level);
void Debug(const std::string& message);
void Info(const std::string& message);
void Warn(const std::string& message);
void Error(const std::string& message);

}  // namespace devo::log

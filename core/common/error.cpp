#include "core/common/error.h"

#include <utility>

namespace devo {
namespace {

std::string Compose(const std::filesystem::path& path, int line, const std::string& message) {
  std::string out = path.string();
  if (line > 0) out += ":" + std::to_string(line);
  out += ": " + message;
  return out;
}

}  // namespace

InputError::InputError(std::filesystem::path path, int line, const std::string& message)
    : std::runtime_error(Compose(path, line, message)),
      path_(std::move(path)),
      line_(line),
      message_(message) {}

void ThrowContractError(const char* condition, const char* file, int line,
                        const std::string& message) {
  throw ContractError(std::string(file) + ":" + std::to_string(line) + ": check failed (" +
                      condition + "): " + message);
}

}  // namespace devo

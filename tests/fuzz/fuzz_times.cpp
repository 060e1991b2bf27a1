// libFuzzer target: KITTI times.txt.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/error.h"
#include "core/io/kitti_odometry.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto times = devo::ParseTimesText(text, "times.txt");
    if (times.empty()) __builtin_trap();
  } catch (const devo::InputError&) {
  }
  return 0;
}

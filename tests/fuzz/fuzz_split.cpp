// libFuzzer target: Monodepth2/Eigen split files.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/error.h"
#include "core/io/kitti_raw.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto refs = devo::ParseSplitText(text, "split.txt");
    for (const auto& r : refs) {
      if (r.frame < 0 || (r.camera != 2 && r.camera != 3)) __builtin_trap();
    }
  } catch (const devo::InputError&) {
  }
  return 0;
}

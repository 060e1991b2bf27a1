// libFuzzer target: trajectory files (KITTI, indexed KITTI, TUM, auto-detected).
// Bad input must end in a typed InputError; anything else (a crash, a sanitizer report, a
// ContractError escaping) is a bug. A file that parses must survive a write/read round trip.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/error.h"
#include "core/io/trajectory_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  devo::TrajectoryFile file;
  try {
    file = devo::ParseTrajectoryText(text, "fuzz.txt");
  } catch (const devo::InputError&) {
    return 0;
  }
  const devo::TrajectoryFormat format = file.format;
  const std::string written = devo::FormatTrajectory(file.trajectory, format);
  const devo::TrajectoryFile back = devo::ParseTrajectoryText(written, "roundtrip.txt", {format});
  if (back.trajectory.size() != file.trajectory.size()) __builtin_trap();
  return 0;
}

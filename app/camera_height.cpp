#include "app/camera_height.h"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/common/error.h"
#include "core/common/text_parse.h"

namespace devo::app {

double ResolveCameraHeight(const std::string& value, const std::filesystem::path& sequence_dir) {
  if (value == "auto") {
    const std::filesystem::path path = sequence_dir / "synth.json";
    if (!std::filesystem::exists(path)) {
      throw ConfigError("--camera-height", 0,
                        fmt::format("auto needs a synthetic sequence's synth.json ({} not found): "
                                    "give the height in metres (KITTI: 1.65)",
                                    path.string()));
    }
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadTextFile(path));
    } catch (const nlohmann::json::exception& e) {
      throw IoError(path, 0, std::string("not valid JSON: ") + e.what());
    }
    if (!j.is_object() || !j.contains("camera_height_m") || !j["camera_height_m"].is_number()) {
      throw IoError(path, 0,
                    "has no camera_height_m (made by an older devo synth): give the height in "
                    "metres");
    }
    const double h = j["camera_height_m"].get<double>();
    if (!(h > 0) || !std::isfinite(h)) throw IoError(path, 0, "camera_height_m must be positive");
    return h;
  }
  double h = 0;
  try {
    size_t used = 0;
    h = std::stod(value, &used);
    if (used != value.size()) h = 0;
  } catch (const std::exception&) {
    h = 0;
  }
  if (!(h > 0) || !std::isfinite(h)) {
    throw ConfigError("--camera-height", 0,
                      fmt::format("must be a height in metres or auto, got '{}'", value));
  }
  return h;
}

}  // namespace devo::app

#include "core/synth/look.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/common/error.h"

namespace devo::synth {

std::vector<std::string> LookNames() {
  return {"default", "overcast", "low-sun", "autumn", "tall-camera", "suburb", "summer"};
}

Look LookByName(const std::string& name) {
  Look l;
  l.name = name;
  if (name == "default") return l;
  if (name == "overcast") {
    l.ambient = 0.85;
    l.direct = 0.15;
    l.saturation = 0.7f;
    l.horizon = {0.78f, 0.79f, 0.80f};
    l.zenith = {0.60f, 0.62f, 0.66f};
    l.cloud = 0.9f;
    return l;
  }
  if (name == "low-sun") {
    l.sun = Eigen::Vector3d(-0.85, -0.22, 0.45).normalized();
    l.ambient = 0.3;
    l.direct = 0.9;
    l.shadows = true;
    l.tint = {1.08f, 0.96f, 0.80f};
    l.horizon = {0.95f, 0.78f, 0.58f};
    l.zenith = {0.36f, 0.48f, 0.72f};
    l.cloud = 0.4f;
    return l;
  }
  if (name == "autumn") {
    l.saturation = 1.25f;
    l.tint = {1.10f, 0.86f, 0.62f};
    return l;
  }
  if (name == "tall-camera") {
    l.camera_height_m = 2.2;
    l.focal_scale = 0.75;
    return l;
  }
  if (name == "suburb") {
    l.suburb = true;
    return l;
  }
  if (name == "summer") {
    l.suburb = true;
    l.ambient = 0.4;
    l.direct = 0.8;
    l.shadows = true;
    l.dappled = true;
    l.vary_sun_and_road = true;
    l.tree_scale = 1.6;
    return l;
  }
  throw ConfigError("--look", 0,
                    fmt::format("unknown look '{}' ({})", name, fmt::join(LookNames(), ", ")));
}

}  // namespace devo::synth

// What a DevNet model folder declares about itself (torch-free): architecture, resolution,
// plane range, normalisation and training state. Stored as meta.json beside model.pt.
#pragma once

#include <cstdint>
#include <string>

namespace devo {

struct ModelSpec {
  int depth_layers = 18;
  int pose_layers = 18;
  int planes = 24;
  int height = 192, width = 640;
  double min_depth_m = 0.1, max_depth_m = 100.0;
  int embedding_frequencies = 3;
  std::string decoder = "paper";  ///< "paper" or "released" (see core/net/devnet.h)
  bool softplus_density = false;
  bool normalize_weights = true;
  double last_interval_m = 1e3;
  double fx_norm = 0.58, fy_norm = 1.92, cx_norm = 0.5, cy_norm = 0.5;
  std::string normalisation = "(x - 0.45) / 0.225";  ///< informative; fixed by the encoder
  std::string storage = "float32";  ///< weights in model.pt: "float32" or "float16" (demo model)
  /// Metres per network unit of depth and translation (a monocular model's scale is its own):
  /// 0 when unknown (old folders; `devo calibrate` finds it). DepthPoseModel applies it.
  double metres_per_unit = 0.0;
  std::string scale_source;  ///< how metres_per_unit was found
  int64_t step = 0;          ///< training step that produced it
  std::string note;          ///< free text (how it was made)
};

}  // namespace devo

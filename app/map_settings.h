// The run config's map.* options as mapping/'s settings (mapping sees no config types).
#pragma once

#include "core/config/run_config.h"
#include "mapping/map_builder.h"

namespace devo::app {

inline MapSettings ToMapSettings(const MapOptions& m) {
  MapSettings s;
  s.resolution_m = m.resolution_m;
  s.max_range_m = m.max_range_m;
  s.min_depth_m = m.min_depth_m;
  s.pixel_step = m.pixel_step;
  s.max_relative_uncertainty = m.max_relative_uncertainty;
  s.uncertainty_vs_median = m.uncertainty_vs_median;
  s.prob_hit = m.prob_hit;
  s.prob_miss = m.prob_miss;
  s.clamp_min = m.clamp_min;
  s.clamp_max = m.clamp_max;
  s.cloud_voxel_m = m.cloud_voxel_m;
  s.outlier_removal = m.outlier_removal;
  s.min_spacing_m = m.min_spacing_m;
  s.min_turn_deg = m.min_turn_deg;
  return s;
}

}  // namespace devo::app

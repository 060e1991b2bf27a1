#include "core/config/run_config.h"

#include <cmath>

#include "core/config/config_reader.h"

namespace devo {

int InferenceThreads(const RunConfig& config) {
  if (config.threads > 0) return config.threads;
  // Measured (2 cores, 50 synthetic frames): DevNet on 1 thread beside the 1-thread solver
  // 0.93 frames/s; on 2 threads beside it 0.83 (the three threads contend); one after the
  // other 0.79.
  return config.refine && config.overlap ? 1 : 2;
}

RunConfig ReadRunConfig(ConfigReader& r) {
  RunConfig c;
  r.Read("threads", &c.threads);
  r.Read("work_width", &c.work_width);
  r.Read("min_frame_contrast", &c.min_frame_contrast);
  r.Read("static_frame_difference", &c.static_frame_difference);
  r.Read("keyframe.max_gap", &c.keyframe.max_gap);
  r.Read("keyframe.flow_t", &c.keyframe.flow_t);
  r.Read("keyframe.flow", &c.keyframe.flow);
  r.Read("keyframe.exposure_log", &c.keyframe.exposure_log);
  r.Read("keyframe.rmse_ratio", &c.keyframe.rmse_ratio);
  r.Read("window", &c.window);
  r.Read("refine.enabled", &c.refine);
  r.Read("refine.overlap", &c.overlap);
  RefineOptions& o = c.refine_options;
  r.Read("refine.max_iterations", &o.max_iterations);
  r.Read("refine.threads", &o.threads);
  r.Read("refine.optimize_depth", &o.optimize_depth);
  r.Read("refine.cell_px", &o.cell_px);
  r.Read("refine.pyramid_levels", &o.pyramid_levels);
  r.Read("refine.gradient_threshold", &o.gradient_threshold);
  r.Read("refine.huber", &o.huber);
  r.Read("refine.photometric_sigma", &o.photometric_sigma);
  r.Read("refine.depth_weight", &o.depth_weight);
  r.Read("refine.depth_prior_weight", &o.depth_prior_weight);
  r.Read("refine.prior_rotation_deg", &o.prior_rotation_deg);
  r.Read("refine.prior_translation_m", &o.prior_translation_m);
  r.Read("refine.occlusion_threshold", &o.occlusion_threshold);
  r.Read("refine.max_depth_m", &o.max_depth_m);
  r.Read("refine.marginalize", &o.marginalize);
  r.Read("refine.epipolar_search", &o.epipolar_search);
  TrackOptions& t = c.tracking;
  r.Read("tracking.enabled", &t.enabled);
  r.Read("tracking.levels", &t.levels);
  r.Read("tracking.window_points", &t.window_points);
  r.Read("tracking.max_iterations", &t.max_iterations);
  r.Read("tracking.huber", &t.huber);
  r.Read("tracking.search_deg", &t.search_deg);
  r.Read("tracking.min_inlier_share", &t.min_inlier_share);
  r.Read("tracking.min_points", &t.min_points);
  r.Read("tracking.max_exposure_log", &t.max_exposure_log);
  r.Read("oracle_depth", &c.oracle_depth);
  r.Read("network_scale", &c.network_scale);
  if (!(c.network_scale >= 0) || !std::isfinite(c.network_scale)) {
    r.Fail("network_scale", "must be a finite number >= 0 (0: the model's own scale)");
  }
  r.Read("camera_height.height_m", &c.camera_height.height_m);
  if (!(c.camera_height.height_m >= 0) || !std::isfinite(c.camera_height.height_m)) {
    r.Fail("camera_height.height_m", "must be a finite number >= 0 (0: off)");
  }
  r.Read("camera_height.window", &c.camera_height.window);
  r.Read("camera_height.road_alignment", &c.camera_height.road_alignment);
  if (c.camera_height.window < 0) r.Fail("camera_height.window", "must be >= 0 (0: all)");
  r.Read("checkpoint_every", &c.checkpoint_every);
  MapOptions& m = c.map;
  r.Read("map.enabled", &m.enabled);
  r.Read("map.resolution_m", &m.resolution_m);
  r.Read("map.max_range_m", &m.max_range_m);
  r.Read("map.min_depth_m", &m.min_depth_m);
  r.Read("map.pixel_step", &m.pixel_step);
  r.Read("map.max_relative_uncertainty", &m.max_relative_uncertainty);
  r.Read("map.uncertainty_vs_median", &m.uncertainty_vs_median);
  r.Read("map.prob_hit", &m.prob_hit);
  r.Read("map.prob_miss", &m.prob_miss);
  r.Read("map.clamp_min", &m.clamp_min);
  r.Read("map.clamp_max", &m.clamp_max);
  r.Read("map.cloud_voxel_m", &m.cloud_voxel_m);
  r.Read("map.outlier_removal", &m.outlier_removal);
  r.Read("map.min_spacing_m", &m.min_spacing_m);
  r.Read("map.min_turn_deg", &m.min_turn_deg);
  OnlineAdaptOptions& a = c.adapt;
  r.Read("adapt.mode", &a.mode);
  if (a.mode != "off" && a.mode != "online") r.Fail("adapt.mode", "must be off or online");
  r.Read("adapt.every_frames", &a.every_frames);
  if (a.every_frames < 3) r.Fail("adapt.every_frames", "must be at least 3");
  r.Read("adapt.steps", &a.steps);
  if (a.steps < 1) r.Fail("adapt.steps", "must be at least 1");
  r.Read("adapt.batch_size", &a.batch_size);
  if (a.batch_size < 1) r.Fail("adapt.batch_size", "must be at least 1");
  r.Read("adapt.scales", &a.scales);
  if (a.scales < 1 || a.scales > 4) r.Fail("adapt.scales", "must be 1 to 4");
  r.Read("adapt.objective", &a.objective);
  if (a.objective != "photometric" && a.objective != "full")
    r.Fail("adapt.objective", "must be photometric or full");
  r.Read("adapt.buffer_frames", &a.buffer_frames);
  if (a.buffer_frames < 3) r.Fail("adapt.buffer_frames", "must be at least 3 (one triplet)");
  r.Read("adapt.lr", &a.lr);
  if (!(a.lr > 0 && a.lr < 1)) r.Fail("adapt.lr", "must be in (0, 1)");
  r.Read("adapt.parts", &a.parts);
  if (a.parts != "decoders" && a.parts != "all") r.Fail("adapt.parts", "must be decoders or all");
  r.Read("adapt.threads", &a.threads);
  if (a.threads < 1) r.Fail("adapt.threads", "must be at least 1");
  r.Read("adapt.nice", &a.nice);
  if (a.nice < 0 || a.nice > 19) r.Fail("adapt.nice", "must be 0 to 19");
  r.Read("adapt.seed", &a.seed);
  if (m.min_spacing_m < 0) r.Fail("map.min_spacing_m", "must be 0 (every keyframe) or positive");
  if (!(m.min_turn_deg > 0)) r.Fail("map.min_turn_deg", "must be positive");
  if (c.threads < 0) r.Fail("threads", "must be 0 (automatic) or a thread count");
  if (c.work_width < 64) r.Fail("work_width", "must be at least 64");
  if (!(c.min_frame_contrast >= 0 && c.min_frame_contrast < 128))
    r.Fail("min_frame_contrast", "must be 0 (off) to 128 grey levels");
  if (!(c.static_frame_difference >= 0 && c.static_frame_difference < 1))
    r.Fail("static_frame_difference", "must be 0 (off) to 1");
  if (c.keyframe.max_gap < 1) r.Fail("keyframe.max_gap", "must be at least 1");
  if (c.window < 2) r.Fail("window", "must be at least 2");
  if (o.max_iterations < 1) r.Fail("refine.max_iterations", "must be at least 1");
  if (o.threads < 1) r.Fail("refine.threads", "must be at least 1");
  if (o.cell_px < 4) r.Fail("refine.cell_px", "must be at least 4");
  if (o.pyramid_levels < 1 || o.pyramid_levels > 4)
    r.Fail("refine.pyramid_levels", "must be 1 to 4");
  if (!(t.search_deg >= 0 && t.search_deg <= 10))
    r.Fail("tracking.search_deg", "must be 0 (off) to 10 degrees");
  if (t.levels < 1 || t.levels > 5) r.Fail("tracking.levels", "must be 1 to 5");
  if (t.max_iterations < 1) r.Fail("tracking.max_iterations", "must be at least 1");
  if (t.huber <= 0) r.Fail("tracking.huber", "must be positive");
  if (!(t.max_exposure_log > 0)) r.Fail("tracking.max_exposure_log", "must be positive");
  if (!(t.min_inlier_share >= 0 && t.min_inlier_share <= 1))
    r.Fail("tracking.min_inlier_share", "must be in [0, 1]");
  if (!(c.keyframe.flow_t > 0)) r.Fail("keyframe.flow_t", "must be positive");
  if (!(c.keyframe.flow > 0)) r.Fail("keyframe.flow", "must be positive");
  if (!(c.keyframe.exposure_log > 0)) r.Fail("keyframe.exposure_log", "must be positive");
  if (!(c.keyframe.rmse_ratio > 1)) r.Fail("keyframe.rmse_ratio", "must exceed 1");
  if (o.huber <= 0) r.Fail("refine.huber", "must be positive");
  if (o.photometric_sigma < 0)
    r.Fail("refine.photometric_sigma", "must be 0 (estimated) or positive");
  if (o.prior_rotation_deg <= 0) r.Fail("refine.prior_rotation_deg", "must be positive");
  if (o.prior_translation_m <= 0) r.Fail("refine.prior_translation_m", "must be positive");
  if (c.checkpoint_every < 1) r.Fail("checkpoint_every", "must be at least 1");
  if (m.resolution_m <= 0) r.Fail("map.resolution_m", "must be positive");
  if (m.max_range_m <= m.min_depth_m) r.Fail("map.max_range_m", "must exceed map.min_depth_m");
  if (m.pixel_step < 1) r.Fail("map.pixel_step", "must be at least 1");
  if (m.prob_hit <= 0.5 || m.prob_hit >= 1) r.Fail("map.prob_hit", "must be in (0.5, 1)");
  if (m.prob_miss <= 0 || m.prob_miss >= 0.5) r.Fail("map.prob_miss", "must be in (0, 0.5)");
  if (m.cloud_voxel_m <= 0) r.Fail("map.cloud_voxel_m", "must be positive");
  r.Finish();
  return c;
}

void WriteRunConfig(const RunConfig& c, ConfigWriter* w) {
  w->Add("threads", c.threads);
  w->Add("work_width", c.work_width);
  w->Add("min_frame_contrast", c.min_frame_contrast);
  w->Add("static_frame_difference", c.static_frame_difference);
  w->Add("keyframe.max_gap", c.keyframe.max_gap);
  w->Add("keyframe.flow_t", c.keyframe.flow_t);
  w->Add("keyframe.flow", c.keyframe.flow);
  w->Add("keyframe.exposure_log", c.keyframe.exposure_log);
  w->Add("keyframe.rmse_ratio", c.keyframe.rmse_ratio);
  w->Add("window", c.window);
  const RefineOptions& o = c.refine_options;
  w->Add("refine.enabled", c.refine);
  w->Add("refine.overlap", c.overlap);
  w->Add("refine.max_iterations", o.max_iterations);
  w->Add("refine.threads", o.threads);
  w->Add("refine.optimize_depth", o.optimize_depth);
  w->Add("refine.cell_px", o.cell_px);
  w->Add("refine.pyramid_levels", o.pyramid_levels);
  w->Add("refine.gradient_threshold", o.gradient_threshold);
  w->Add("refine.huber", o.huber);
  w->Add("refine.photometric_sigma", o.photometric_sigma);
  w->Add("refine.depth_weight", o.depth_weight);
  w->Add("refine.depth_prior_weight", o.depth_prior_weight);
  w->Add("refine.prior_rotation_deg", o.prior_rotation_deg);
  w->Add("refine.prior_translation_m", o.prior_translation_m);
  w->Add("refine.occlusion_threshold", o.occlusion_threshold);
  w->Add("refine.max_depth_m", o.max_depth_m);
  w->Add("refine.marginalize", o.marginalize);
  w->Add("refine.epipolar_search", o.epipolar_search);
  const TrackOptions& t = c.tracking;
  w->Add("tracking.enabled", t.enabled);
  w->Add("tracking.levels", t.levels);
  w->Add("tracking.window_points", t.window_points);
  w->Add("tracking.max_iterations", t.max_iterations);
  w->Add("tracking.huber", t.huber);
  w->Add("tracking.search_deg", t.search_deg);
  w->Add("tracking.min_inlier_share", t.min_inlier_share);
  w->Add("tracking.min_points", t.min_points);
  w->Add("tracking.max_exposure_log", t.max_exposure_log);
  w->Add("oracle_depth", c.oracle_depth);
  w->Add("network_scale", c.network_scale);
  w->Add("camera_height.height_m", c.camera_height.height_m);
  w->Add("camera_height.window", c.camera_height.window);
  w->Add("camera_height.road_alignment", c.camera_height.road_alignment);
  w->Add("checkpoint_every", c.checkpoint_every);
  const MapOptions& m = c.map;
  w->Add("map.enabled", m.enabled);
  w->Add("map.resolution_m", m.resolution_m);
  w->Add("map.max_range_m", m.max_range_m);
  w->Add("map.min_depth_m", m.min_depth_m);
  w->Add("map.pixel_step", m.pixel_step);
  w->Add("map.max_relative_uncertainty", m.max_relative_uncertainty);
  w->Add("map.uncertainty_vs_median", m.uncertainty_vs_median);
  w->Add("map.prob_hit", m.prob_hit);
  w->Add("map.prob_miss", m.prob_miss);
  w->Add("map.clamp_min", m.clamp_min);
  w->Add("map.clamp_max", m.clamp_max);
  w->Add("map.cloud_voxel_m", m.cloud_voxel_m);
  w->Add("map.outlier_removal", m.outlier_removal);
  w->Add("map.min_spacing_m", m.min_spacing_m);
  w->Add("map.min_turn_deg", m.min_turn_deg);
  const OnlineAdaptOptions& a = c.adapt;
  w->Add("adapt.mode", a.mode);
  w->Add("adapt.every_frames", a.every_frames);
  w->Add("adapt.steps", a.steps);
  w->Add("adapt.batch_size", a.batch_size);
  w->Add("adapt.scales", a.scales);
  w->Add("adapt.objective", a.objective);
  w->Add("adapt.buffer_frames", a.buffer_frames);
  w->Add("adapt.lr", a.lr);
  w->Add("adapt.parts", a.parts);
  w->Add("adapt.threads", a.threads);
  w->Add("adapt.nice", a.nice);
  w->Add("adapt.seed", a.seed);
}

}  // namespace devo

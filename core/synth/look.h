// Appearances of the synthetic street (`devo synth --look NAME`): the same world generator
// (geometry, path, textures' patterns) seen under another light, palette or camera, to
// measure a model on a domain it was not trained on with exact ground truth.
//   default      the town: the look stages 1-2 of the bundled model were trained on
//   overcast     soft light from everywhere, a grey sky, washed-out colours
//   low-sun      a low sun from the left, strong direct light, cast shadows, warm tint
//   autumn       another palette: facades, cars and grass shifted to ochre and brown
//   tall-camera  the default light seen from 2.2 m (a van) through a wider lens (focal x0.75)
//   suburb       another layout under the default light: lawns and trees along the road,
//                hedges, lower houses set back 10-25 m (the only look that changes geometry)
//   summer       the suburb with taller trees (x1.6, their crowns over the road) under a
//                high sun: cast shadows, dappled under the crowns (light through the gaps
//                between leaves); the sun's direction and the road's brightness (dark
//                asphalt to sunlit concrete) drawn for each world
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace devo::synth {

struct Look {
  std::string name = "default";
  Eigen::Vector3d sun = Eigen::Vector3d(0.45, -0.75, 0.5).normalized();  ///< towards the sun
  double ambient = 0.6, direct = 0.4;  ///< shading = ambient + direct max(0, n . sun)
  bool shadows = false;                ///< direct light blocked by what lies toward the sun
  /// Albedo grading: grey + saturation (c - grey), then times tint (identity by default).
  float saturation = 1.0f;
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();
  Eigen::Vector3f horizon{0.86f, 0.89f, 0.93f}, zenith{0.33f, 0.52f, 0.84f};
  float cloud = 0.7f;             ///< cloud cover's weight in the sky colour
  double camera_height_m = 1.65;  ///< above the road
  double focal_scale = 1.0;       ///< focal length relative to KITTI's camera 2
  bool suburb = false;            ///< the suburb's layout instead of the town's facades
  /// Crowns cast dappled shadows: a shadow ray passes a crown where the leaves leave a gap.
  bool dappled = false;
  /// The sun's direction (elevation 35-60 deg, any azimuth) and the road's brightness
  /// (0.30-0.60, the default's 0.30 the darkest) drawn from the world's seed.
  bool vary_sun_and_road = false;
  /// The suburb's trees this many times as tall and wide (their lowest leaves stay over
  /// 1.8 m up at 1.6: the camera passes under the crowns that hang over the road).
  double tree_scale = 1.0;

  bool GradesAlbedo() const { return saturation != 1.0f || tint != Eigen::Vector3f::Ones(); }
};

/// The look called `name`; throws ConfigError naming `--look` and the known names.
Look LookByName(const std::string& name);
std::vector<std::string> LookNames();

}  // namespace devo::synth

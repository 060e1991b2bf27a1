devo_library(geometry
  SOURCES se3.cpp pinhole_camera.cpp umeyama.cpp trajectory.cpp ground_plane.cpp
  PUBLIC devo_common Eigen3::Eigen)

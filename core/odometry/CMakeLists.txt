# The tracker: torch-free (it sees DevNet through core/net/depth_pose_model.h) and
# solver-free (it sees the backend through core/refine/window_refiner.h and frame_tracker.h).
devo_library(odometry
  SOURCES odometry.cpp keyframe_policy.cpp camera_height_scale.cpp
  PUBLIC devo_config devo_refine devo_net devo_geometry opencv_core
  PRIVATE devo_common opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)

devo_library(io
  SOURCES kitti_calib.cpp kitti_odometry.cpp kitti_raw.cpp trajectory_io.cpp image_io.cpp
  PUBLIC devo_geometry opencv_core
  PRIVATE opencv_imgcodecs opencv_imgproc fmt::fmt)

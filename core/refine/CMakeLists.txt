# Window refinement: the interface is solver-neutral; Ceres stays private to this target and
# lives in ceres/.
devo_library(refine
  SOURCES ceres/ceres_refiner.cpp
  PUBLIC devo_geometry opencv_core
  PRIVATE devo_common Ceres::ceres opencv_imgproc)

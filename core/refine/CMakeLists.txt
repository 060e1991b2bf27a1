# The direct backend: point selection and pyramids, the frame tracker, the window refinement
# and the marginalisation prior; the interfaces are solver-neutral, Ceres stays private to
# this target and lives in ceres/.
devo_library(refine
  SOURCES keyframe_data.cpp marginalization.cpp tracking_reference.cpp epipolar_search.cpp
          ceres/pose_block.cpp ceres/delta_frame.cpp ceres/photometric_cost.cpp ceres/marginal_prior_cost.cpp
          ceres/ceres_refiner.cpp ceres/ceres_tracker.cpp ceres/ceres_road_alignment.cpp
  PUBLIC devo_geometry opencv_core Eigen3::Eigen
  PRIVATE devo_common Ceres::ceres opencv_imgproc)

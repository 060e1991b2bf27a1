# Mapping: OctoMap and PCL stay private to this target; its header speaks OpenCV, Eigen and
# devo's geometry types.
add_library(devo_mapping map_builder.cpp map_accuracy.cpp octree_file_check.cpp)
target_include_directories(devo_mapping PUBLIC ${DEVO_ROOT_INCLUDE})
target_include_directories(devo_mapping SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS} ${PCL_INCLUDE_DIRS})
target_link_libraries(devo_mapping
  PUBLIC devo_geometry devo_common opencv_core
  PRIVATE devo_synth opencv_imgproc opencv_imgcodecs ${OCTOMAP_LIBRARIES} ${PCL_LIBRARIES} fmt::fmt)

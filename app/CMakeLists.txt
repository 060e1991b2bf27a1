add_executable(devo main.cpp stop_signal.cpp camera_height.cpp depth_items.cpp cmd_calibrate.cpp cmd_eval.cpp cmd_demo.cpp cmd_synth.cpp cmd_depth.cpp cmd_train.cpp cmd_adapt.cpp adapt.cpp cmd_eval_depth.cpp cmd_run.cpp cmd_map.cpp run_pipeline.cpp source_tree.cpp)
target_include_directories(devo PRIVATE ${DEVO_ROOT_INCLUDE})
target_compile_definitions(devo PRIVATE DEVO_VERSION="${PROJECT_VERSION}")
# The checkout's path goes into one small unit only, so the other objects do not depend on the
# folder and ccache serves clones elsewhere (CI's) from this one's objects.
set_source_files_properties(source_tree.cpp PROPERTIES
  COMPILE_DEFINITIONS "DEVO_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")
target_link_libraries(devo PRIVATE devo_eval devo_odometry devo_mapping devo_train devo_config devo_synth devo_net devo_io devo_common CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json opencv_imgproc)
# tcmalloc: LibTorch's large per-frame intermediates otherwise page-fault in afresh with
# glibc malloc (see performance notes); linked, not preloaded, so every run gets it.
find_library(TCMALLOC_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
if(TCMALLOC_LIBRARY AND NOT DEVO_SANITIZE AND NOT DEVO_BUILD_FUZZERS)
  target_link_libraries(devo PRIVATE ${TCMALLOC_LIBRARY})
endif()

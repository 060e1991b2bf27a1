find_package(GTest REQUIRED)
include(GoogleTest)

# Real KITTI fixtures live beside the project (../shared/data); tests skip when absent.
get_filename_component(DEVO_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)

# The build's paths go into one small library (tests/support/build_paths.h): every test object
# is then the same whichever folder the checkout is in, and ccache serves a clone in another
# folder (CI's) from this one's objects.
add_library(devo_test_paths STATIC support/build_paths.cpp)
target_include_directories(devo_test_paths PUBLIC ${DEVO_ROOT_INCLUDE})
target_compile_definitions(devo_test_paths PRIVATE
  DEVO_SHARED_DATA="${DEVO_SHARED_DATA}"
  DEVO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  DEVO_BINARY="$<TARGET_FILE:devo>")

function(devo_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${DEVO_ROOT_INCLUDE})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} devo_test_paths GTest::gtest GTest::gtest_main
    GTest::gmock)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

devo_test(common_test
  SOURCES core/common/text_parse_test.cpp core/common/atomic_file_test.cpp core/common/progress_test.cpp
          core/common/background_queue_test.cpp core/common/thread_clock_test.cpp
  LIBS devo_common)
devo_test(geometry_test
  SOURCES core/geometry/se3_test.cpp core/geometry/umeyama_test.cpp core/geometry/pinhole_camera_test.cpp
          core/geometry/ground_plane_test.cpp
  LIBS devo_geometry)
devo_test(odometry_test
  SOURCES core/odometry/camera_height_scale_test.cpp
  LIBS devo_odometry devo_synth)
devo_test(io_test
  SOURCES core/io/trajectory_io_test.cpp core/io/kitti_calib_test.cpp core/io/kitti_odometry_test.cpp
          core/io/kitti_raw_test.cpp core/io/image_io_test.cpp
  LIBS devo_io opencv_imgcodecs)
devo_test(eval_test
  SOURCES core/eval/kitti_metric_test.cpp core/eval/ate_rpe_test.cpp core/eval/evaluate_test.cpp
          core/eval/reference_estimates_test.cpp core/eval/plots_test.cpp
          core/eval/analysis_tools_test.cpp
  LIBS devo_eval nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
devo_test(app_test
  SOURCES app/cli_test.cpp app/adapt_test.cpp
  LIBS devo_common nlohmann_json::nlohmann_json opencv_imgcodecs)
add_dependencies(app_test devo)
devo_test(synth_test
  SOURCES core/synth/synthetic_sequence_test.cpp
  LIBS devo_synth devo_io opencv_imgproc opencv_imgcodecs)
devo_test(net_test
  SOURCES core/net/volume_renderer_test.cpp core/net/devnet_test.cpp core/net/weight_import_test.cpp
          core/net/inference_ops_test.cpp core/net/packed_conv_test.cpp core/net/batch_norm_test.cpp
  LIBS devo_net_torch devo_common nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc)
devo_test(train_test
  SOURCES core/train/losses_test.cpp core/train/objective_test.cpp core/train/process_group_test.cpp
          core/train/validation_test.cpp core/train/online_adapter_test.cpp
  LIBS devo_train_torch devo_synth devo_common nlohmann_json::nlohmann_json opencv_imgproc)
devo_test(refine_test
  SOURCES core/refine/ceres_refiner_test.cpp core/refine/photometric_cost_test.cpp
          core/refine/delta_frame_test.cpp
          core/refine/marginalization_test.cpp core/refine/frame_tracker_test.cpp
          core/refine/tracking_reference_test.cpp core/refine/epipolar_search_test.cpp
          core/refine/road_alignment_test.cpp
  LIBS devo_refine devo_synth opencv_imgproc Ceres::ceres)
devo_test(config_test
  SOURCES core/config/config_reader_test.cpp
  LIBS devo_config)
devo_test(depth_metrics_test
  SOURCES core/eval/depth_metrics_test.cpp
  LIBS devo_eval)
devo_test(crash_resume_test
  SOURCES app/crash_resume_test.cpp app/fault_injection_test.cpp
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(crash_resume_test devo)
devo_test(distributed_train_test
  SOURCES app/distributed_train_test.cpp
  LIBS devo_net_torch nlohmann_json::nlohmann_json)
add_dependencies(distributed_train_test devo)
devo_test(mapping_test
  SOURCES mapping/map_builder_test.cpp mapping/octree_file_check_test.cpp
  LIBS devo_mapping devo_synth ${OCTOMAP_LIBRARIES})
target_include_directories(mapping_test SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

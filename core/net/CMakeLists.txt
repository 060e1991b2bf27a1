
# LibTorch stays private to this target (and core/train): public headers that name torch
# types are included only by those two folders; depth_pose_model.h is torch-free.
devo_library(net
  SOURCES resnet_encoder.cpp depth_decoder.cpp volume_renderer.cpp pose_net.cpp devnet.cpp checkpoint.cpp
          depth_pose_model.cpp weight_import.cpp released_decoder.cpp inference_ops.cpp
  PUBLIC devo_geometry opencv_core
  PRIVATE devo_common opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)
# The torch-facing headers need torch's include paths and ABI flag where they are used
# (tests, benchmarks, core/train), so the target exports them for those consumers only.
target_link_libraries(devo_net PRIVATE ${TORCH_LIBRARIES})
target_include_directories(devo_net SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
add_library(devo_net_torch INTERFACE)
target_link_libraries(devo_net_torch INTERFACE devo_net ${TORCH_LIBRARIES})

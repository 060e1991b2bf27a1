# Self-supervised training: LibTorch is private here too (see core/net).
devo_library(train
  SOURCES losses.cpp triplet_dataset.cpp batch_loader.cpp objective.cpp trainer.cpp
  PUBLIC devo_net devo_config
  PRIVATE devo_io devo_common ${TORCH_LIBRARIES} opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(devo_train SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
add_library(devo_train_torch INTERFACE)
target_link_libraries(devo_train_torch INTERFACE devo_train devo_net_torch)

# Self-supervised training: LibTorch is private here too (see core/net).
devo_library(train
  SOURCES losses.cpp
  PUBLIC devo_net
  PRIVATE ${TORCH_LIBRARIES})
target_include_directories(devo_train SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
add_library(devo_train_torch INTERFACE)
target_link_libraries(devo_train_torch INTERFACE devo_train devo_net_torch)

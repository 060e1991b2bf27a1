# Self-supervised training: LibTorch is private here too (see core/net).
devo_library(train
  SOURCES losses.cpp triplet_dataset.cpp batch_loader.cpp objective.cpp process_group.cpp validation.cpp
    trainer.cpp online_adapter.cpp
  PUBLIC devo_net devo_config
  PRIVATE devo_io devo_common ${TORCH_LIBRARIES} opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)
target_include_directories(devo_train SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# c10d's Gloo process group (process_group.cpp): LibTorch builds it into libtorch_cpu; its
# header is guarded by USE_C10D_GLOO and includes Debian's libgloo-dev headers.
find_path(GLOO_INCLUDE_DIR gloo/algorithm.h REQUIRED)
set_source_files_properties(process_group.cpp PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO=1)
target_include_directories(devo_train SYSTEM PRIVATE ${GLOO_INCLUDE_DIR})
# online_adapter.cpp sets its worker thread's OpenMP team (LibTorch's backend, see core/net).
find_package(OpenMP COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  target_link_libraries(devo_train PRIVATE OpenMP::OpenMP_CXX)
endif()
add_library(devo_train_torch INTERFACE)
target_link_libraries(devo_train_torch INTERFACE devo_train devo_net_torch)

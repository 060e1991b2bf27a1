
# LibTorch stays private to this target (and core/train): public headers that name torch
# types are included only by those two folders; depth_pose_model.h is torch-free.
devo_library(net
  SOURCES resnet_encoder.cpp batch_norm.cpp depth_decoder.cpp volume_renderer.cpp pose_net.cpp devnet.cpp checkpoint.cpp
          depth_pose_model.cpp weight_import.cpp released_decoder.cpp inference_ops.cpp
          render_kernel.cpp packed_conv.cpp max_pool.cpp onednn_engine.cpp
  PUBLIC devo_geometry opencv_core
  PRIVATE devo_common opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)
# The torch-facing headers need torch's include paths and ABI flag where they are used
# (tests, benchmarks, core/train), so the target exports them for those consumers only.
target_link_libraries(devo_net PRIVATE ${TORCH_LIBRARIES})
# The renderer's vector loop (render_kernel_avx2.cpp): AVX2 + FMA with SLEEF's expm1 (Debian's
# libsleef-dev, the vector math library LibTorch itself uses), chosen at run time when the CPU
# has AVX2; elsewhere the scalar loop runs.
find_path(SLEEF_INCLUDE_DIR sleef.h)
find_library(SLEEF_LIBRARY sleef)
if(SLEEF_INCLUDE_DIR AND SLEEF_LIBRARY AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(devo_net PRIVATE render_kernel_avx2.cpp)
  set_source_files_properties(render_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  target_include_directories(devo_net SYSTEM PRIVATE ${SLEEF_INCLUDE_DIR})
  target_link_libraries(devo_net PRIVATE ${SLEEF_LIBRARY})
  target_compile_definitions(devo_net PRIVATE DEVO_RENDER_AVX2=1)
else()
  message(STATUS "devo: no SLEEF or not x86-64: the renderer runs its scalar loop")
endif()
target_include_directories(devo_net SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
# at::parallel_for is a header template that runs in parallel only where the caller is built
# with OpenMP (LibTorch's own backend): without it, devo's loops over pixels ran on one thread.
# (gcc's libgomp, the runtime LibTorch uses, always comes with gcc; another compiler without an
# OpenMP runtime, such as the clang build of the fuzz targets, which never runs these loops,
# builds them serial.)
find_package(OpenMP COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  target_link_libraries(devo_net PRIVATE OpenMP::OpenMP_CXX)
else()
  message(WARNING "devo: no OpenMP for ${CMAKE_CXX_COMPILER_ID}: devo_net's pixel loops run on one thread")
endif()
# oneDNN (Debian's libdnnl-dev: the same libdnnl.so.2 LibTorch runs its convolutions with)
# for the packed inference convolutions (packed_conv.cpp).
# (found by hand: Debian's dnnl-config.cmake asks for OpenCL, which the CPU engine never uses).
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)
find_library(DNNL_LIBRARY dnnl REQUIRED)
target_include_directories(devo_net SYSTEM PRIVATE ${DNNL_INCLUDE_DIR})
target_link_libraries(devo_net PRIVATE ${DNNL_LIBRARY})
add_library(devo_net_torch INTERFACE)
target_link_libraries(devo_net_torch INTERFACE devo_net ${TORCH_LIBRARIES})

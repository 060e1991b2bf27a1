cmake_minimum_required(VERSION 3.22)
project(devo VERSION 0.1.0 LANGUAGES C CXX)

option(DEVO_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(DEVO_BUILD_BENCHMARKS "Build the Google Benchmark binaries" OFF)
option(DEVO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEVO_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wno-deprecated-copy)
if(DEVO_SANITIZE OR DEVO_BUILD_FUZZERS)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting glibc's 16-byte malloc alignment and switches to its own
  # aligned allocation, so memory allocated by the uninstrumented PCL libraries (plain malloc)
  # would be freed by our code with Eigen's handmade free: a mismatch ASan reports. Keep the
  # libraries' choice (x86-64 glibc and ASan both return 16-byte aligned blocks).
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(DEVO_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DEVO_BUILD_FUZZERS needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Ceres REQUIRED)  # linked only by core/refine
find_package(octomap REQUIRED)  # linked only by mapping/
# PCL's config pulls VTK, whose targets name MPI::MPI_C: find MPI first, here at the top so
# that every folder linking mapping/ (a static library) sees the imported targets.
find_package(MPI REQUIRED COMPONENTS C)
find_package(PCL REQUIRED COMPONENTS common io filters)  # linked only by mapping/
find_package(PkgConfig REQUIRED)
find_package(Torch REQUIRED)  # linked only by core/net (and its torch-facing consumers)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)

# Include paths are rooted at the repository root: #include "core/io/trajectory_io.h".
set(DEVO_ROOT_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}")

add_subdirectory(core)
add_subdirectory(mapping)
add_subdirectory(app)

if(DEVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEVO_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(DEVO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

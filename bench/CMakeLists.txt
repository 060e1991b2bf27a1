find_package(benchmark REQUIRED)
get_filename_component(DEVO_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)

add_executable(eval_bench eval_bench.cpp)
target_include_directories(eval_bench PRIVATE ${DEVO_ROOT_INCLUDE})
target_compile_definitions(eval_bench PRIVATE DEVO_SHARED_DATA="${DEVO_SHARED_DATA}")
target_link_libraries(eval_bench PRIVATE devo_eval devo_io benchmark::benchmark)

add_executable(synth_bench synth_bench.cpp)
target_include_directories(synth_bench PRIVATE ${DEVO_ROOT_INCLUDE})
target_link_libraries(synth_bench PRIVATE devo_synth opencv_core benchmark::benchmark)

add_executable(net_bench net_bench.cpp)
target_include_directories(net_bench PRIVATE ${DEVO_ROOT_INCLUDE})
target_link_libraries(net_bench PRIVATE devo_net_torch)
find_library(TCMALLOC_BENCH_LIBRARY NAMES tcmalloc_minimal libtcmalloc_minimal.so.4)
if(TCMALLOC_BENCH_LIBRARY AND NOT DEVO_SANITIZE)
  target_link_libraries(net_bench PRIVATE ${TCMALLOC_BENCH_LIBRARY})
endif()

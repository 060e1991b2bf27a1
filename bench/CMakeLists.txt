find_package(benchmark REQUIRED)
get_filename_component(DEVO_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)

add_executable(eval_bench eval_bench.cpp)
target_include_directories(eval_bench PRIVATE ${DEVO_ROOT_INCLUDE})
target_compile_definitions(eval_bench PRIVATE DEVO_SHARED_DATA="${DEVO_SHARED_DATA}")
target_link_libraries(eval_bench PRIVATE devo_eval devo_io benchmark::benchmark)

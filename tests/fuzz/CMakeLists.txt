# libFuzzer targets (clang only): scripts/fuzz.sh configures a clang build with
# DEVO_BUILD_FUZZERS=ON and runs each target on its seed corpus in tests/fuzz/corpus/.
foreach(target trajectory calib times split)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${DEVO_ROOT_INCLUDE})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE devo_io)
endforeach()

add_executable(fuzz_config fuzz_config.cpp)
target_include_directories(fuzz_config PRIVATE ${DEVO_ROOT_INCLUDE})
target_compile_options(fuzz_config PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_config PRIVATE devo_config)

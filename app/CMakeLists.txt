add_executable(devo main.cpp cmd_eval.cpp cmd_demo.cpp cmd_synth.cpp)
target_include_directories(devo PRIVATE ${DEVO_ROOT_INCLUDE})
target_compile_definitions(devo PRIVATE DEVO_VERSION="${PROJECT_VERSION}"
  DEVO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(devo PRIVATE devo_eval devo_synth devo_io devo_common CLI11::CLI11 fmt::fmt)

# One library target per folder; dependencies point one way:
# common -> geometry -> io -> {synth, eval}. Heavy libraries are linked PRIVATE.
function(devo_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(devo_${name} ${ARG_SOURCES})
  target_include_directories(devo_${name} PUBLIC ${DEVO_ROOT_INCLUDE})
  target_link_libraries(devo_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
endfunction()

add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(config)
add_subdirectory(synth)
add_subdirectory(net)
add_subdirectory(train)
add_subdirectory(refine)
add_subdirectory(odometry)
add_subdirectory(eval)

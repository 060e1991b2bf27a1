devo_library(synth
  SOURCES noise.cpp camera_path.cpp street_world.cpp frame_faults.cpp look.cpp synthetic_sequence.cpp
  PUBLIC devo_geometry opencv_core
  PRIVATE devo_io devo_common opencv_imgproc fmt::fmt nlohmann_json::nlohmann_json)

devo_library(common
  SOURCES error.cpp atomic_file.cpp text_parse.cpp log.cpp progress.cpp
  PRIVATE spdlog::spdlog fmt::fmt)

devo_library(common
  SOURCES error.cpp atomic_file.cpp text_parse.cpp log.cpp progress.cpp background_queue.cpp
    thread_clock.cpp
  PUBLIC Threads::Threads
  PRIVATE spdlog::spdlog fmt::fmt)

# Option structs and the one YAML loader: yaml-cpp stays private here.
devo_library(config
  SOURCES config_reader.cpp train_config.cpp run_config.cpp
  PUBLIC devo_common devo_refine
  PRIVATE yaml-cpp fmt::fmt)

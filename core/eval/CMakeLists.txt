devo_library(eval
  SOURCES depth_metrics.cpp alignment.cpp kitti_metric.cpp ate_rpe.cpp association.cpp evaluate.cpp report_json.cpp report_text.cpp plots.cpp
  PUBLIC devo_geometry devo_io
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt PkgConfig::PLPLOT)

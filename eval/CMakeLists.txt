# Evaluation: F-scores (nanoflann KD-trees), later the in-process runner and reports.
add_library(aurora_eval STATIC metrics.cc)
target_link_libraries(aurora_eval PUBLIC aurora_mesh Eigen3::Eigen)
aurora_warnings(aurora_eval)

# Evaluation: F-scores (nanoflann KD-trees) and the in-process episode runner.
add_library(aurora_eval STATIC metrics.cc episode_config.cc episode_record.cc episode_runner.cc report.cc)
target_link_libraries(aurora_eval PUBLIC aurora_mesh aurora_sim Eigen3::Eigen aurora_camera
                      aurora_hand aurora_tracker aurora_fusion aurora_planner)
aurora_warnings(aurora_eval)

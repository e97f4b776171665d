# Every tool parses its flags with CLI11 (tools/flags.h); the logic lives in libraries.
add_executable(aurora-log-summary log_summary.cc)
target_link_libraries(aurora-log-summary PRIVATE aurora_common CLI11::CLI11)
aurora_warnings(aurora-log-summary)
install(TARGETS aurora-log-summary RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(aurora-render-views render_views.cc)
target_link_libraries(aurora-render-views PRIVATE aurora_camera CLI11::CLI11)
target_compile_definitions(aurora-render-views PRIVATE AURORA_CONFIG_DIR_FOR_TOOLS="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-render-views)

add_executable(aurora-teleop teleop.cc)
target_link_libraries(aurora-teleop PRIVATE aurora_common CLI11::CLI11)
aurora_warnings(aurora-teleop)
install(TARGETS aurora-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The tools over eval/ that read the shipped configs: an episode (run), a replay, the tracker
# on a YCBInEOAT-layout dataset (`./aurora track`) and sim sequences in that layout.
foreach(tool run replay make-dataset track-dataset)
  string(REPLACE "-" "_" source ${tool})
  add_executable(aurora-${tool} ${source}.cc)
  target_link_libraries(aurora-${tool} PRIVATE aurora_eval CLI11::CLI11)
  target_compile_definitions(aurora-${tool} PRIVATE
    AURORA_CONFIG_DIR_FOR_TOOLS="${AURORA_CONFIG_DIR}")
  aurora_warnings(aurora-${tool})
endforeach()

add_executable(aurora-render-report-figures render_report_figures.cc)
target_link_libraries(aurora-render-report-figures PRIVATE aurora_figures CLI11::CLI11)
aurora_warnings(aurora-render-report-figures)

# Batch experiments (Python driver over aurora-run), next to the binaries it runs.
configure_file(aurora-experiment ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/aurora-experiment COPYONLY)
configure_file(experiment_episodes.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/experiment_episodes.py COPYONLY)

add_executable(aurora-make-shapes make_shapes.cc)
target_link_libraries(aurora-make-shapes PRIVATE aurora_mesh CLI11::CLI11)
aurora_warnings(aurora-make-shapes)


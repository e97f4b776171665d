add_executable(aurora-log-summary log_summary.cc)
target_link_libraries(aurora-log-summary PRIVATE aurora_common)
aurora_warnings(aurora-log-summary)
install(TARGETS aurora-log-summary RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(aurora-render-views render_views.cc)
target_link_libraries(aurora-render-views PRIVATE aurora_camera)
target_compile_definitions(aurora-render-views PRIVATE AURORA_CONFIG_DIR_FOR_TOOLS="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-render-views)

add_executable(aurora-teleop teleop.cc)
target_link_libraries(aurora-teleop PRIVATE aurora_common)
aurora_warnings(aurora-teleop)
install(TARGETS aurora-teleop RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(aurora-run run.cc)
target_link_libraries(aurora-run PRIVATE aurora_eval)
target_compile_definitions(aurora-run PRIVATE AURORA_CONFIG_DIR_FOR_TOOLS="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-run)

add_executable(aurora-render-report-figures render_report_figures.cc)
target_link_libraries(aurora-render-report-figures PRIVATE aurora_figures)
aurora_warnings(aurora-render-report-figures)

add_executable(aurora-log-summary log_summary.cc)
target_link_libraries(aurora-log-summary PRIVATE aurora_common)
aurora_warnings(aurora-log-summary)
install(TARGETS aurora-log-summary RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The library shared by every service: bus, event loop, status, config loading, geometry.
add_library(aurora_common STATIC
  bus/allocator_tuning.cc
  bus/bus.cc
  bus/event_loop.cc
  bus/lcm_url.cc
  bus/service_main.cc
  bus/status_reporter.cc
  config/config_loader.cc
  config/rig_calibration.cc
  geometry/pose.cc
)
target_include_directories(aurora_common PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_common PUBLIC aurora_lcmtypes aurora_proto Eigen3::Eigen
                      PkgConfig::LCM Threads::Threads)
target_compile_definitions(aurora_common PRIVATE
  AURORA_SOURCE_CONFIG_DIR="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora_common)

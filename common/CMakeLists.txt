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
  geometry/point_index.cc
  geometry/pose.cc
)
target_include_directories(aurora_common PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_common PUBLIC aurora_lcmtypes aurora_proto Eigen3::Eigen
                      PkgConfig::LCM Threads::Threads)
target_compile_definitions(aurora_common PRIVATE
  AURORA_SOURCE_CONFIG_DIR="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora_common)

# Meshes: the object library, mesh I/O (Assimp), sampling, solid textures. No bus.
file(GLOB AURORA_MESH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cc)
add_library(aurora_mesh STATIC ${AURORA_MESH_SOURCES})
target_include_directories(aurora_mesh PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_mesh PUBLIC Eigen3::Eigen PRIVATE assimp::assimp)
aurora_warnings(aurora_mesh)

# Simulation models shared by the sim camera and the sim hand (hand geometry, motion).
file(GLOB AURORA_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cc)
add_library(aurora_sim STATIC ${AURORA_SIM_SOURCES})
target_include_directories(aurora_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_sim PUBLIC aurora_common aurora_mesh aurora_proto Eigen3::Eigen)
aurora_warnings(aurora_sim)

# Image codecs (PNG via libpng, JPEG via libjpeg-turbo) and their wire conversions.
file(GLOB AURORA_IMAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/image/*.cc)
add_library(aurora_image STATIC ${AURORA_IMAGE_SOURCES})
target_include_directories(aurora_image PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_image PUBLIC aurora_lcmtypes PRIVATE PNG::PNG ZLIB::ZLIB
                      PkgConfig::TURBOJPEG)
aurora_warnings(aurora_image)

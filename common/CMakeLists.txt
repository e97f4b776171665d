# Shared libraries. Core (no bus, cmake/AuroraCore.cmake): base (config, geometry, clock),
# mesh, sim, image. With the bus: wire (ToLcm / FromLcm of shared types), bus (typed pub/sub,
# event loop, status, service main).

aurora_core_library(aurora_base
  SOURCES config/config_loader.cc config/rig_calibration.cc geometry/point_index.cc
          geometry/pose.cc
  LIBS aurora_proto Eigen3::Eigen)


# Meshes: the object library, mesh I/O (Assimp), sampling.
file(GLOB AURORA_MESH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cc)
aurora_core_library(aurora_mesh SOURCES ${AURORA_MESH_SOURCES} LIBS Eigen3::Eigen)
target_link_libraries(aurora_mesh PRIVATE assimp::assimp)

# Simulation models shared by the sim camera and the sim hand (hand geometry, motion).
file(GLOB AURORA_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cc)
aurora_core_library(aurora_sim SOURCES ${AURORA_SIM_SOURCES}
                    LIBS aurora_base aurora_mesh aurora_proto Eigen3::Eigen)

# Images: PNG (libpng) and JPEG (libjpeg-turbo), in memory and as files.
aurora_core_library(aurora_image SOURCES image/png.cc image/jpeg.cc)
target_link_libraries(aurora_image PRIVATE PNG::PNG ZLIB::ZLIB PkgConfig::TURBOJPEG)

# The wire layer: pure conversions between core types and the lcm-gen types.
add_library(aurora_wire STATIC wire/cloud_wire.cc wire/image_wire.cc wire/pose_wire.cc)
target_include_directories(aurora_wire PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_wire PUBLIC aurora_lcmtypes aurora_image aurora_sim Eigen3::Eigen)
aurora_warnings(aurora_wire)

# The bus: typed pub/sub over LCM, the event loop, status and heartbeats, the service main.
add_library(aurora_bus STATIC
  bus/allocator_tuning.cc
  bus/bus.cc
  bus/fault_injection.cc
  bus/event_loop.cc
  bus/lcm_url.cc
  bus/memq_fork.cc
  bus/service_main.cc
  bus/status_reporter.cc
)
target_include_directories(aurora_bus PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(aurora_bus PUBLIC aurora_lcmtypes aurora_base PkgConfig::LCM Threads::Threads)
target_link_libraries(aurora_bus PRIVATE CLI11::CLI11)  # ParseServiceArgs
target_compile_definitions(aurora_bus PRIVATE AURORA_SOURCE_CONFIG_DIR="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora_bus)

# What a service adapter, a tool or a test on the bus links.
add_library(aurora_common INTERFACE)
target_link_libraries(aurora_common INTERFACE aurora_bus aurora_wire aurora_base)

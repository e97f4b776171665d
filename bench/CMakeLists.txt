# Benchmarks: `./aurora bench NAME` runs build/bin/aurora-bench-NAME. Each prints readable
# figures and, as its last line, one JSON object with them.
add_executable(aurora-bench-bus bus_bench.cc)
target_link_libraries(aurora-bench-bus PRIVATE aurora_camera)
target_compile_definitions(aurora-bench-bus PRIVATE AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-bench-bus)

add_executable(aurora-bench-camera camera_bench.cc)
target_link_libraries(aurora-bench-camera PRIVATE aurora_camera aurora_hand)
target_compile_definitions(aurora-bench-camera PRIVATE AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-bench-camera)

add_executable(aurora-bench-realtime realtime_bench.cc)
target_link_libraries(aurora-bench-realtime PRIVATE aurora_camera aurora_hand aurora_tracker)
target_compile_definitions(aurora-bench-realtime PRIVATE AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-bench-realtime)

add_executable(aurora-bench-fusion fusion_bench.cc)
target_link_libraries(aurora-bench-fusion PRIVATE aurora_camera aurora_fusion)
target_compile_definitions(aurora-bench-fusion PRIVATE AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-bench-fusion)

add_executable(aurora-bench-episode episode_bench.cc)
target_link_libraries(aurora-bench-episode PRIVATE aurora_eval)
target_compile_definitions(aurora-bench-episode PRIVATE AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora-bench-episode)

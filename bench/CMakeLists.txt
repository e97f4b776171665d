# Benchmarks: `./aurora bench NAME` runs build/bin/aurora-bench-NAME. Each prints readable
# figures and, as its last line, one JSON object with them.
function(aurora_bench name)
  add_executable(aurora-bench-${name} ${name}_bench.cc)
  target_link_libraries(aurora-bench-${name} PRIVATE ${ARGN} CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_definitions(aurora-bench-${name} PRIVATE
    AURORA_CONFIG_DIR_FOR_BENCH="${AURORA_CONFIG_DIR}")
  aurora_warnings(aurora-bench-${name})
endfunction()

aurora_bench(bus aurora_camera)
aurora_bench(camera aurora_camera aurora_hand)
aurora_bench(realtime aurora_camera aurora_hand aurora_tracker aurora_viewer)
aurora_bench(fusion aurora_camera aurora_fusion)
aurora_bench(fusion_memory aurora_fusion)
aurora_bench(episode aurora_eval)
aurora_bench(meshing_options aurora_eval aurora_fusion)
aurora_bench(planner aurora_planner aurora_mesh)
aurora_bench(planner_memory aurora_planner)
aurora_bench(tracker aurora_camera aurora_hand_core aurora_tracker)

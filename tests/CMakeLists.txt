find_package(GTest REQUIRED)
include(GoogleTest)

# All unit tests in one binary: many small files compile in parallel and link once.
file(GLOB_RECURSE AURORA_UNIT_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(FILTER AURORA_UNIT_TEST_SOURCES EXCLUDE REGEX "/integration/|/hardware/|/hand/torch/")
add_executable(aurora_unit_tests ${AURORA_UNIT_TEST_SOURCES})
target_link_libraries(aurora_unit_tests PRIVATE
  aurora_camera aurora_hand aurora_tracker aurora_fusion aurora_planner aurora_mesh aurora_sim
  aurora_image aurora_eval aurora_figures aurora_viewer
  GTest::gtest GTest::gmock GTest::gtest_main)
target_compile_definitions(aurora_unit_tests PRIVATE
  AURORA_TEST_CONFIG_DIR="${AURORA_CONFIG_DIR}"
  AURORA_LCMTYPES_DIR="${CMAKE_SOURCE_DIR}/lcmtypes")
aurora_warnings(aurora_unit_tests)
gtest_discover_tests(aurora_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Hardware: the hand's device backends against emulated devices (a Dynamixel bus on a
# pseudo-terminal), label `hardware`.
file(GLOB_RECURSE AURORA_HARDWARE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER AURORA_HARDWARE_TEST_SOURCES INCLUDE REGEX "/hardware/")
list(FILTER AURORA_HARDWARE_TEST_SOURCES EXCLUDE REGEX "/hardware/vm/")
add_executable(aurora_hardware_tests ${AURORA_HARDWARE_TEST_SOURCES})
target_link_libraries(aurora_hardware_tests PRIVATE aurora_hand util GTest::gtest GTest::gtest_main)
target_include_directories(aurora_hardware_tests PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(aurora_hardware_tests PRIVATE
  AURORA_TEST_CONFIG_DIR="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora_hardware_tests)
gtest_discover_tests(aurora_hardware_tests TEST_PREFIX "hardware."
                     PROPERTIES LABELS hardware RUN_SERIAL TRUE TIMEOUT 120 DISCOVERY_TIMEOUT 60)

# The hand's learned-policy executor: a TorchScript MLP written by make_policy.py (Debian's
# python3-torch, run as a fixture) through the plugin, checked step by step against the same
# network evaluated with Eigen. Only where libtorch and python3-torch are installed.
if(AURORA_HAVE_TORCH)
  find_program(AURORA_TORCH_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)
  execute_process(COMMAND ${AURORA_TORCH_PYTHON} -c "import torch" RESULT_VARIABLE torch_py
                  OUTPUT_QUIET ERROR_QUIET)
  if(torch_py EQUAL 0)
    add_executable(aurora_policy_tests services/hand/torch/torchscript_policy_test.cc
                   services/hand/hardware/dynamixel_emulator.cc)
    target_link_libraries(aurora_policy_tests PRIVATE aurora_hand nlohmann_json::nlohmann_json
                          util GTest::gtest GTest::gmock GTest::gtest_main)
    target_include_directories(aurora_policy_tests PRIVATE ${CMAKE_SOURCE_DIR})
    aurora_warnings(aurora_policy_tests)
    add_dependencies(aurora_policy_tests aurora_hand_torch_policy)
    set(policy_dir ${CMAKE_BINARY_DIR}/test_policy)
    add_test(NAME hardware.policy_make_torchscript_mlp
             COMMAND ${AURORA_TORCH_PYTHON}
                     ${CMAKE_CURRENT_SOURCE_DIR}/services/hand/torch/make_policy.py ${policy_dir})
    set_tests_properties(hardware.policy_make_torchscript_mlp PROPERTIES
      LABELS hardware FIXTURES_SETUP hand_policy TIMEOUT 120)
    gtest_discover_tests(aurora_policy_tests TEST_PREFIX "hardware."
      PROPERTIES LABELS hardware FIXTURES_REQUIRED hand_policy RUN_SERIAL TRUE TIMEOUT 120
                 ENVIRONMENT AURORA_TEST_POLICY_DIR=${policy_dir} DISCOVERY_TIMEOUT 60)
  else()
    message(STATUS "${AURORA_TORCH_PYTHON} cannot import torch: no TorchScript policy tests "
                   "(install python3-torch)")
  endif()
endif()

# Hardware on a real kernel: the Allegro backend on SocketCAN (vcan) and the GPIO reader on
# gpio-sim, inside a QEMU guest booted from Debian's kernel (tests/hardware/vm_kernel_test.sh:
# installs and caches what it needs as root; skipped without root unless CI=true, where it
# fails with its reason). The binary runs only there.
file(GLOB AURORA_VM_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/services/hand/hardware/vm/*.cc)
add_executable(aurora_vm_tests ${AURORA_VM_TEST_SOURCES}
               ${CMAKE_CURRENT_SOURCE_DIR}/services/hand/hardware/hand_device_errors_test.cc)
target_link_libraries(aurora_vm_tests PRIVATE aurora_hand GTest::gtest GTest::gmock
                      GTest::gtest_main)
target_include_directories(aurora_vm_tests PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(aurora_vm_tests PRIVATE AURORA_TEST_CONFIG_DIR="${AURORA_CONFIG_DIR}")
aurora_warnings(aurora_vm_tests)
add_test(NAME hardware.vm_kernel_allegro_can_and_gpio
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hardware/vm_kernel_test.sh --copy ${AURORA_CONFIG_DIR}
                 -- "$<TARGET_FILE:aurora_vm_tests> --gtest_color=no")
set_tests_properties(hardware.vm_kernel_allegro_can_and_gpio PROPERTIES
  LABELS hardware TIMEOUT 600 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# Networked: real processes over UDP multicast, inside a network namespace of the test's own.
add_executable(aurora_udpm_test integration/udpm_multiprocess_test.cc)
target_link_libraries(aurora_udpm_test PRIVATE aurora_common GTest::gtest GTest::gtest_main)
target_compile_definitions(aurora_udpm_test PRIVATE
  AURORA_TEST_CONFIG_DIR="${AURORA_CONFIG_DIR}"
  AURORA_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
aurora_warnings(aurora_udpm_test)
add_dependencies(aurora_udpm_test aurora-camera aurora-tracker)
add_test(NAME networked.udpm_2mb_30hz_logger_logplayer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/run_in_netns.sh
                 $<TARGET_FILE:aurora_udpm_test>)
set_tests_properties(networked.udpm_2mb_30hz_logger_logplayer PROPERTIES
  LABELS networked TIMEOUT 120 RUN_SERIAL TRUE)

# lcm-spy: the types jar has a class for every .lcm type (skipped without a JDK).
add_test(NAME spy.types_jar_has_every_type
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy/types_jar_test.sh
                 ${CMAKE_BINARY_DIR}/java/aurora_lcmtypes.jar ${CMAKE_SOURCE_DIR}/lcmtypes)
set_tests_properties(spy.types_jar_has_every_type PROPERTIES LABELS spy SKIP_RETURN_CODE 77)

# The single-host procman launcher: parsing, refusals, start order, respawn, stop order.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# A Python test run in a network namespace of its own, given the folder of the binaries.
function(aurora_netns_py_test name script labels timeout)
  add_test(NAME ${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/run_in_netns.sh
                   ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script}
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout} RUN_SERIAL TRUE)
endfunction()

add_test(NAME procman.launcher
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/procman/launcher_test.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(procman.launcher PROPERTIES LABELS procman TIMEOUT 120 RUN_SERIAL TRUE)

# Networked: the shipped sim.pmd with the real services and lcm-logger; respawn, stop order.
aurora_netns_py_test(networked.sim_session_respawn_and_stop procman/sim_session_test.py "networked" 120)

# The launcher's sheriff and deputy roles over LCM (procman's channels and types): orders out,
# reports back, respawn on the deputy, an absent deputy named, a deputy without its sheriff
# keeps its commands running, a duplicate deputy refused, a command's output (lines, bytes that
# are not UTF-8, a 270 KB burst) in the sheriff's run folder exactly, in bounded PM_OUTPUT
# messages. (~25-32 s)
aurora_netns_py_test(procman.sheriff_and_deputies procman/deputies_test.py "procman;networked" 120)

# Networked: the same seeded episode in-process and multi-process (procman file, lcm-logger),
# and replays of the recording (own log reader; lcm-logplayer into fresh processes).
aurora_netns_py_test(networked.episode_modes_and_replay integration/episode_modes_test.py "networked" 300)

# Architecture: the core libraries cannot include the bus, the wire layer or lcm-gen types.
add_test(NAME architecture.core_libraries_have_no_bus
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/core_has_no_bus_test.sh
                 ${CMAKE_CXX_COMPILER} ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/gen)
set_tests_properties(architecture.core_libraries_have_no_bus PROPERTIES LABELS unit TIMEOUT 120)

# Networked: fusion starts late, after the first keyframes went to nobody; it asks for them
# again and the real-time episode completes on every keyframe, with no fallback.
aurora_netns_py_test(networked.late_fusion_start_recovers_every_keyframe integration/late_start_test.py "networked" 180)

# Faults: messages dropped (10 %), or dropped, duplicated and reordered (1 % each), on every
# channel of every service of a real-time episode: it completes, F@5 within 5 % of clean.
aurora_netns_py_test(faults.dropped_duplicated_reordered_messages integration/faults_test.py "faults;networked" 300)

# Faults: fusion killed (SIGKILL) mid-episode and respawned: it asks for every keyframe again
# and the episode completes on all of them, F@5 within 5 % of the unfaulted run. The planner,
# the tracker (with fusion after it), the hand and the camera killed the same way, one run
# each, take their checkpoints back. (Six 12 s sessions.)
aurora_netns_py_test(faults.fusion_killed_and_respawned integration/kill_test.py "faults;networked" 420)

# Multi-host: the rig over two network namespaces joined by a veth pair (camera + hand deputy on
# one, the pipeline deputy and the sheriff on the other, procman/sim_two_hosts.pmd, ttl=1): the
# seeded lockstep episode gives the one-host report; with ttl=0 nothing crosses; every shipped
# URL says ttl=0. (One episode on one host, one over two, ~65 s.)
aurora_netns_py_test(multihost.two_namespaces_episode_and_ttl integration/multihost_test.py "networked;multihost" 300)

# Episodes back to back (the soak's mode): two real-time episodes in one session, the second
# from nothing (keyframe ids from 0, a new cloud, its own first plan and mesh).
aurora_netns_py_test(networked.episodes_back_to_back integration/episodes_test.py "networked" 180)

# The launcher package's parser, exec-word expansion and the deputy's bounded reader of its
# commands' logs (output_tail), tested on the modules directly.
foreach(t pmd exec_words output_tail)
  add_test(NAME procman.${t}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/procman/${t}_test.py
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(procman.${t} PROPERTIES LABELS "procman;unit" TIMEOUT 60)
endforeach()

# The experiments' tables (tools/experiment_tables.py) on synthetic episode records: means,
# stds, paired wins, kept shares, timelines; the episode helpers' seeds, folders and ETA.
add_test(NAME tools.experiment_tables
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/experiment_tables_test.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(tools.experiment_tables PROPERTIES LABELS unit TIMEOUT 60)

# Every C++ source is formatted by the project's .clang-format.
add_test(NAME architecture.sources_are_formatted
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/architecture/format_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(architecture.sources_are_formatted PROPERTIES LABELS unit TIMEOUT 120
                     SKIP_RETURN_CODE 77)

# The live view: Foxglove protocol, MCAP export, the page in Chromium (services/viewer/).
include(${CMAKE_CURRENT_SOURCE_DIR}/services/viewer/viewer_tests.cmake)

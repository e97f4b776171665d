# Fuzz targets (libFuzzer, clang only): configured by `-DAURORA_FUZZ_ONLY=ON` with clang++ in
# a build tree of their own (build-fuzz/, made by `./aurora test` and `./aurora bench fuzz`):
# the libraries they need are built there with -fsanitize=fuzzer-no-link,address,undefined.
# Each target is a CTest test (label `fuzz`): a short seeded run, then every file of its
# regression folder tests/fuzz/regressions/<target>/ (every crash ever found becomes one).
set(AURORA_FUZZ_TARGETS lcm_decode config image mesh log)
set(AURORA_FUZZ_SECONDS 8 CACHE STRING "Seconds each fuzz test runs in ctest")

foreach(name ${AURORA_FUZZ_TARGETS})
  add_executable(aurora_fuzz_${name} ${name}_fuzz.cc)
  target_compile_options(aurora_fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(aurora_fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(aurora_fuzz_${name} PRIVATE aurora_common aurora_mesh aurora_image)
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:aurora_fuzz_${name}>
                   ${regressions} ${AURORA_FUZZ_SECONDS})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()

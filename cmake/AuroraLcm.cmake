# lcm-gen wrappers. Generated code exists only in the build tree (build/gen).

# aurora_lcm_cpp(TARGET files...): an INTERFACE target whose include path has <aurora/*.hpp>.
function(aurora_lcm_cpp target)
  # A folder of its own, so that only targets linking the types can include them.
  set(out_dir ${CMAKE_BINARY_DIR}/gen/lcm)
  set(headers)
  foreach(lcm_file ${ARGN})
    get_filename_component(stem ${lcm_file} NAME_WE)          # aurora_pose_t
    string(REGEX REPLACE "^aurora_" "" type_name ${stem})     # pose_t
    list(APPEND headers ${out_dir}/aurora/${type_name}.hpp)
  endforeach()
  add_custom_command(
    OUTPUT ${headers}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND ${LCM_GEN_EXECUTABLE} --cpp --cpp-std c++11 --cpp-hpath ${out_dir} ${ARGN}
    COMMAND ${CMAKE_COMMAND} "-DHEADERS=${headers}" -P ${CMAKE_SOURCE_DIR}/cmake/BoundLcmArrays.cmake
    DEPENDS ${ARGN} ${CMAKE_SOURCE_DIR}/cmake/BoundLcmArrays.cmake
    COMMENT "lcm-gen: C++ headers for ${target}"
    VERBATIM)
  add_custom_target(${target}_gen DEPENDS ${headers})
  add_library(${target} INTERFACE)
  add_dependencies(${target} ${target}_gen)
  # SYSTEM: generated code is not ours to warn about.
  target_include_directories(${target} SYSTEM INTERFACE ${out_dir})
  target_link_libraries(${target} INTERFACE PkgConfig::LCM)
endfunction()

# aurora_lcm_java_jar(TARGET files...): a jar of the types for lcm-spy, when a JDK is present.
# Sets AURORA_LCMTYPES_JAR in the parent scope (empty without a JDK).
function(aurora_lcm_java_jar target)
  find_program(JAVAC_EXECUTABLE javac)
  find_program(JAR_EXECUTABLE jar)
  set(lcm_jar /usr/share/java/lcm.jar)
  if(NOT JAVAC_EXECUTABLE OR NOT JAR_EXECUTABLE OR NOT EXISTS ${lcm_jar})
    message(STATUS "No JDK or no lcm.jar: the lcm-spy types jar is not built")
    set(AURORA_LCMTYPES_JAR "" PARENT_SCOPE)
    return()
  endif()
  set(java_dir ${CMAKE_BINARY_DIR}/gen/java)
  set(class_dir ${CMAKE_BINARY_DIR}/gen/java-classes)
  set(jar_file ${CMAKE_BINARY_DIR}/java/aurora_lcmtypes.jar)
  add_custom_command(
    OUTPUT ${jar_file}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${java_dir} ${class_dir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${java_dir} ${class_dir} ${CMAKE_BINARY_DIR}/java
    COMMAND ${LCM_GEN_EXECUTABLE} --java --jpath ${java_dir} ${ARGN}
    COMMAND ${CMAKE_COMMAND} -D SRC_DIR=${java_dir} -D OUT_DIR=${class_dir}
            -D JAVAC=${JAVAC_EXECUTABLE} -D CLASSPATH=${lcm_jar}
            -P ${CMAKE_SOURCE_DIR}/cmake/CompileJava.cmake
    COMMAND ${JAR_EXECUTABLE} cf ${jar_file} -C ${class_dir} .
    DEPENDS ${ARGN} ${CMAKE_SOURCE_DIR}/cmake/CompileJava.cmake
    COMMENT "lcm-gen + javac: ${jar_file}"
    VERBATIM)
  add_custom_target(${target} ALL DEPENDS ${jar_file})
  set(AURORA_LCMTYPES_JAR ${jar_file} PARENT_SCOPE)
endfunction()

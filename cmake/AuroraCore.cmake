# Core libraries: the algorithms, which must not know the bus (DESIGN.md §5, STYLE.md 1).
#
# Two build facts make that so:
# - every source of a core library is compiled with AURORA_CORE_LIBRARY defined, and every
#   header of common/bus/ and common/wire/ refuses to compile then (common/wire/wire_only.h);
#   lcm-gen's headers live in their own include folder (build/gen/lcm) that only targets
#   linking aurora_lcmtypes see;
# - aurora_check_core_libraries() (called once, after every target exists) walks each core
#   library's link closure and stops the configure step if LCM, the lcm-gen types, the bus or
#   the wire layer is in it.

set_property(GLOBAL PROPERTY AURORA_CORE_LIBRARIES "")

# aurora_core_library(NAME SOURCES... [LIBS libs...]): a static core library.
function(aurora_core_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE AURORA_CORE_LIBRARY)
  target_link_libraries(${name} PUBLIC ${ARG_LIBS})
  aurora_warnings(${name})
  set_property(GLOBAL APPEND PROPERTY AURORA_CORE_LIBRARIES ${name})
endfunction()

set(AURORA_BUS_TARGETS aurora_lcmtypes aurora_bus aurora_wire aurora_common PkgConfig::LCM)

function(_aurora_link_closure target out_var)
  set(seen ${${out_var}})
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(libs ${target} INTERFACE_LINK_LIBRARIES)
  else()
    get_target_property(libs ${target} LINK_LIBRARIES)
  endif()
  if(NOT libs)
    set(libs "")
  endif()
  foreach(lib ${libs})
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" lib "${lib}")
    if(lib IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${lib})
    if(TARGET ${lib} AND lib MATCHES "^aurora_")
      _aurora_link_closure(${lib} seen)
    endif()
  endforeach()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

function(aurora_check_core_libraries)
  get_property(cores GLOBAL PROPERTY AURORA_CORE_LIBRARIES)
  foreach(core ${cores})
    set(closure "")
    _aurora_link_closure(${core} closure)
    foreach(bad ${AURORA_BUS_TARGETS})
      if(bad IN_LIST closure)
        message(FATAL_ERROR "core library ${core} links ${bad}: core libraries do not know the "
                            "bus (move the code that needs it into the service adapter)")
      endif()
    endforeach()
  endforeach()
  list(LENGTH cores n)
  message(STATUS "Core libraries without the bus: ${n} checked")
endfunction()

# protoc wrapper: config messages compiled into one static library; output in build/gen only.
# Import paths are relative to the source root (import "common/proto/field_rules.proto").
function(aurora_proto_library target)
  set(out_dir ${CMAKE_BINARY_DIR}/gen)
  set(srcs)
  set(hdrs)
  set(abs_protos)
  foreach(proto ${ARGN})
    string(REGEX REPLACE "\\.proto$" "" stem ${proto})
    list(APPEND srcs ${out_dir}/${stem}.pb.cc)
    list(APPEND hdrs ${out_dir}/${stem}.pb.h)
    list(APPEND abs_protos ${CMAKE_SOURCE_DIR}/${proto})
  endforeach()
  add_custom_command(
    OUTPUT ${srcs} ${hdrs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out_dir}
    COMMAND protobuf::protoc --proto_path=${CMAKE_SOURCE_DIR} --cpp_out=${out_dir} ${ARGN}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DEPENDS ${abs_protos} protobuf::protoc
    COMMENT "protoc: ${target}"
    VERBATIM)
  add_library(${target} STATIC ${srcs} ${hdrs})
  target_include_directories(${target} SYSTEM PUBLIC ${out_dir})
  target_link_libraries(${target} PUBLIC protobuf::libprotobuf)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
